//! Section IV-B1: the task-space DS with a state-dependent attractor.

use nalgebra::Matrix3;

use crate::coordination::attractor_pair::AttractorPair;
use crate::error::{ControllerError, ensure_finite};
use crate::types::TaskVector;

/// Eq. 6: ẋ^d = f(x, z) = −(z A_x + ż I)(x⁽²⁾ − x⁽¹⁾) − A_x (x − x⁽²⁾), with A_x ≻ 0.
///
/// The paper's choice (Section IV-B3) is A_x = 5 I, the [`Default`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[doc(alias("Eq. 1", "Eq. 6"))]
pub struct TaskSpaceDs {
    a_x: Matrix3<f64>,
}

impl Default for TaskSpaceDs {
    fn default() -> Self {
        Self {
            a_x: Matrix3::identity() * 5.0,
        }
    }
}

impl TaskSpaceDs {
    /// Eq. 6 with a symmetric positive-definite state matrix A_x (checked by Cholesky).
    pub fn new(a_x: Matrix3<f64>) -> Result<Self, ControllerError> {
        ensure_finite(a_x.as_slice(), "A_x")?;
        if (a_x - a_x.transpose()).amax() > 1e-12 * a_x.amax().max(1.0) {
            return Err(ControllerError::InvalidParameter {
                name: "A_x",
                reason: "must be symmetric",
            });
        }
        if a_x.cholesky().is_none() {
            return Err(ControllerError::InvalidParameter {
                name: "A_x",
                reason: "must be positive definite",
            });
        }
        Ok(Self { a_x })
    }

    /// A_x.
    pub fn state_matrix(&self) -> &Matrix3<f64> {
        &self.a_x
    }

    /// Eq. 6: the desired fingertip velocity ẋ^d for position `x`, DS variable `z` and its
    /// rate `z_dot` (ż of Eq. 5).
    #[inline]
    pub fn velocity(&self, pair: &AttractorPair, x: &TaskVector, z: f64, z_dot: f64) -> TaskVector {
        let d = pair.direction();
        -(self.a_x * d * z + d * z_dot) - self.a_x * (x - pair.end())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_at_intermediate_target_when_z_is_still() {
        let f = TaskSpaceDs::default();
        let p = AttractorPair::new(
            TaskVector::new(0.0, 0.0, 0.1),
            TaskVector::new(0.05, 0.0, 0.0),
        )
        .unwrap();
        let z = 0.4;
        assert!(f.velocity(&p, &p.target_point(z), z, 0.0).norm() < 1e-15);
    }

    #[test]
    fn rejects_indefinite_matrix() {
        assert!(TaskSpaceDs::new(-Matrix3::identity()).is_err());
        assert!(
            TaskSpaceDs::new(Matrix3::new(1.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)).is_err()
        );
    }
}
