//! Fixed-size types of one finger (n_j = 4 joints) and of the hand (4 fingers, 16 joints).

use nalgebra::{SMatrix, SVector, Vector3};

/// Joints per finger, n_j.
pub const JOINTS_PER_FINGER: usize = 4;
/// Fingers of the hand.
pub const FINGERS: usize = 4;
/// Joints of the hand.
pub const HAND_JOINTS: usize = FINGERS * JOINTS_PER_FINGER;
/// Dimension of the controllable state ζ of one finger, 2 n_j.
pub const STATE_DIM: usize = 2 * JOINTS_PER_FINGER;

/// A vector over one finger's joints (q, q̇, τ, r).
pub type JointVector = SVector<f64, JOINTS_PER_FINGER>;
/// ζ = [qᵀ, q̇ᵀ]ᵀ (Section V-B ordering, used throughout this crate).
pub type JointState = SVector<f64, STATE_DIM>;
/// The fingertip's translational Jacobian ∂x/∂q, 3 × n_j.
pub type FingerJacobian = SMatrix<f64, 3, JOINTS_PER_FINGER>;
/// A fingertip position or velocity in the hand frame, d_x = 3.
pub type TaskVector = Vector3<f64>;
/// Joint limits (min, max) of one finger.
pub type JointLimits = [(f64, f64); JOINTS_PER_FINGER];

/// Builds ζ = [q; q̇].
#[inline]
pub fn joint_state(q: &JointVector, qd: &JointVector) -> JointState {
    let mut zeta = JointState::zeros();
    zeta.fixed_rows_mut::<JOINTS_PER_FINGER>(0).copy_from(q);
    zeta.fixed_rows_mut::<JOINTS_PER_FINGER>(JOINTS_PER_FINGER)
        .copy_from(qd);
    zeta
}
