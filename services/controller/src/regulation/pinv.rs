//! Appendix B-A, first form: an IK to ζ^d, then r = −B_r† A_r ζ^d.

use nalgebra::Matrix3;

use crate::error::{ControllerError, ensure_positive};
use crate::joint_control::reference_model::ReferenceModel;
use crate::regulation::posture::posture_velocity;
use crate::regulation::{RegulationInput, RegulationOutput, RegulationStatus, widened_limits};
use crate::types::{JOINTS_PER_FINGER as NJ, JointVector, joint_state};

/// The default k of the posture term, 1/s: 0, off. With k = 1 (the distance from the middle of
/// the joint ranges along the null space halving in ≈ 0.7 s) Fig. 8 tracked about as well and
/// Table I's grasps were no better (docs/notes/2026-12-18-fig8-start-and-posture.md).
pub const DEFAULT_POSTURE_GAIN: f64 = 0.0;

/// Damped-least-squares IK: q̇' = Jᵀ (J Jᵀ + λ² I)⁻¹ ẋ^d (the minimiser of
/// ‖J q̇' − ẋ^d‖² + λ² ‖q̇'‖²) plus, with k > 0, Eq. 23's posture term in J's null space
/// (`src/regulation/posture.rs`: −k N (q − q̄), q̄ the middle of the joint ranges), clamped to
/// the velocity limits, then q' = q + q̇' dt (Eq. 23's third constraint) clamped to the joint
/// limits, q̇' recomputed as (q' − q)/dt so the pair stays consistent, and r = −B_r† A_r ζ^d
/// with ζ^d = [q'ᵀ, q̇'ᵀ]ᵀ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DampedLeastSquares {
    damping: f64,
    velocity_limit: [f64; NJ],
    posture_gain: f64,
}

impl Default for DampedLeastSquares {
    fn default() -> Self {
        Self {
            damping: 0.01,
            velocity_limit: [3.0; NJ],
            posture_gain: DEFAULT_POSTURE_GAIN,
        }
    }
}

impl DampedLeastSquares {
    /// DLS with damping λ > 0 (metres) and symmetric joint-velocity limits (rad/s), without the
    /// posture term ([`DampedLeastSquares::with_posture_gain`] adds it).
    pub fn new(damping: f64, velocity_limit: [f64; NJ]) -> Result<Self, ControllerError> {
        ensure_positive(damping, "damping")?;
        for v in velocity_limit {
            ensure_positive(v, "velocity_limit")?;
        }
        Ok(Self {
            damping,
            velocity_limit,
            posture_gain: 0.0,
        })
    }

    /// The same IK with the posture term's k ≥ 0 (1/s; 0: plain damped least squares).
    pub fn with_posture_gain(self, gain: f64) -> Result<Self, ControllerError> {
        if !(gain.is_finite() && gain >= 0.0) {
            return Err(ControllerError::InvalidParameter {
                name: "posture_gain",
                reason: "must be finite and >= 0",
            });
        }
        Ok(Self {
            posture_gain: gain,
            ..self
        })
    }

    /// k of the posture term.
    pub fn posture_gain(&self) -> f64 {
        self.posture_gain
    }

    /// λ.
    pub fn damping(&self) -> f64 {
        self.damping
    }

    /// |q̇'ⱼ| limits.
    pub fn velocity_limit(&self) -> &[f64; NJ] {
        &self.velocity_limit
    }

    /// ζ^d and r for one finger.
    pub fn solve(&self, model: &ReferenceModel, input: &RegulationInput<'_>) -> RegulationOutput {
        let j = input.jacobian;
        let jjt = j * j.transpose() + Matrix3::identity() * (self.damping * self.damping);
        let mut qd = match jjt.cholesky() {
            Some(ch) => j.transpose() * ch.solve(input.x_dot_desired),
            None => JointVector::zeros(),
        };
        qd += posture_velocity(input.q, input.joint_limits, j, self.posture_gain);
        let (lo, hi) = widened_limits(input.q, input.joint_limits);
        let mut qp = JointVector::zeros();
        for k in 0..NJ {
            qd[k] = qd[k].clamp(-self.velocity_limit[k], self.velocity_limit[k]);
            qp[k] = (input.q[k] + qd[k] * input.dt).clamp(lo[k], hi[k]);
            qd[k] = (qp[k] - input.q[k]) / input.dt;
        }
        let zeta_desired = joint_state(&qp, &qd);
        RegulationOutput {
            r: model.regulation_signal(&zeta_desired),
            zeta_desired,
            task_residual: j * qd - input.x_dot_desired,
            status: RegulationStatus::PseudoInverse,
        }
    }
}
