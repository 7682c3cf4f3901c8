//! Appendix B-A: the regulation signal r and the desired joint state ζ^d from ẋ^d.

pub mod pinv;
pub mod posture;
pub mod qp;
pub mod qp_condensed;

use crate::types::{FingerJacobian, JointLimits, JointState, JointVector, TaskVector};

/// What both IK paths read.
#[derive(Debug, Clone, Copy)]
pub struct RegulationInput<'a> {
    /// Current joint positions qᵢ.
    pub q: &'a JointVector,
    /// Fingertip Jacobian J(qᵢ).
    pub jacobian: &'a FingerJacobian,
    /// Desired fingertip velocity ẋᵢ^d (Eq. 6).
    pub x_dot_desired: &'a TaskVector,
    /// Joint position limits.
    pub joint_limits: &'a JointLimits,
    /// Control period dt, seconds.
    pub dt: f64,
}

/// Which path produced a [`RegulationOutput`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RegulationStatus {
    /// Damped-least-squares pseudo-inverse IK.
    #[default]
    PseudoInverse,
    /// The QP of Eq. 23 solved (clarabel `Solved`).
    QpSolved,
    /// The QP of Eq. 23 solved to reduced accuracy (clarabel `AlmostSolved`).
    QpAlmostSolved,
    /// The QP failed this cycle; the pseudo-inverse result was used instead.
    QpFallback,
}

/// The regulation signal and the desired state it came from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RegulationOutput {
    /// r (n_j).
    pub r: JointVector,
    /// ζ^d = [q'ᵀ, q̇'ᵀ]ᵀ.
    pub zeta_desired: JointState,
    /// δ = J q̇' − ẋ^d, the task-velocity residual (Eq. 23's slack).
    pub task_residual: TaskVector,
    /// Which path produced it.
    pub status: RegulationStatus,
}

/// The box for q' that never asks to move further outside the limits than q already is:
/// [min(q_min, q), max(q_max, q)] (keeps Eq. 23 feasible when q sits slightly past a limit).
#[inline]
pub(crate) fn widened_limits(q: &JointVector, limits: &JointLimits) -> ([f64; 4], [f64; 4]) {
    let mut lo = [0.0; 4];
    let mut hi = [0.0; 4];
    for j in 0..4 {
        lo[j] = limits[j].0.min(q[j]);
        hi[j] = limits[j].1.max(q[j]);
    }
    (lo, hi)
}
