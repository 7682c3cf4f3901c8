//! Section IV-A/IV-B2: the pair of attractors x⁽¹⁾, x⁽²⁾ of one fingertip, the target points on
//! their connecting line and the measured relative distance α.

use crate::error::{ControllerError, ensure_finite};
use crate::types::TaskVector;

/// Segments shorter than this (metres) are treated as a single point.
pub const MIN_SEGMENT_LENGTH: f64 = 1e-9;

/// The attractors x⁽¹⁾ (where the task begins) and x⁽²⁾ (where it ends) of one fingertip.
///
/// A zero-length pair (x⁽¹⁾ = x⁽²⁾, a finger that stays put in a segment) is allowed: its
/// relative distance α reads 0 (the end point) and Eq. 6 reduces to ẋ = −A_x (x − x⁽²⁾).
#[derive(Debug, Clone, Copy, PartialEq)]
#[doc(alias("Eq. 3", "Eq. 4", "Eq. 7"))]
pub struct AttractorPair {
    x1: TaskVector,
    x2: TaskVector,
    /// x⁽²⁾ − x⁽¹⁾.
    direction: TaskVector,
    /// 1/‖x⁽²⁾ − x⁽¹⁾‖², 0 for a zero-length pair.
    inv_length_sq: f64,
}

impl AttractorPair {
    /// A pair from x⁽¹⁾ to x⁽²⁾; rejects non-finite coordinates.
    pub fn new(x1: TaskVector, x2: TaskVector) -> Result<Self, ControllerError> {
        ensure_finite(x1.as_slice(), "attractor x(1)")?;
        ensure_finite(x2.as_slice(), "attractor x(2)")?;
        let direction = x2 - x1;
        let len_sq = direction.norm_squared();
        let inv_length_sq = if len_sq > MIN_SEGMENT_LENGTH * MIN_SEGMENT_LENGTH {
            1.0 / len_sq
        } else {
            0.0
        };
        Ok(Self {
            x1,
            x2,
            direction,
            inv_length_sq,
        })
    }

    /// x⁽¹⁾.
    pub fn start(&self) -> &TaskVector {
        &self.x1
    }

    /// x⁽²⁾.
    pub fn end(&self) -> &TaskVector {
        &self.x2
    }

    /// x⁽²⁾ − x⁽¹⁾.
    pub fn direction(&self) -> &TaskVector {
        &self.direction
    }

    /// Whether x⁽¹⁾ and x⁽²⁾ coincide.
    pub fn is_degenerate(&self) -> bool {
        self.inv_length_sq == 0.0
    }

    /// Eq. 3 / Eq. 4: the point x⁽²⁾ − z (x⁽²⁾ − x⁽¹⁾) at relative distance z from x⁽²⁾
    /// (x^d for z = z^d, the intermediate target x* for the DS variable z).
    #[inline]
    pub fn target_point(&self, z: f64) -> TaskVector {
        self.x2 - self.direction * z
    }

    /// Eq. 7: α = (x⁽²⁾ − x)ᵀ (x⁽²⁾ − x⁽¹⁾) / ‖x⁽²⁾ − x⁽¹⁾‖².
    #[inline]
    pub fn relative_distance(&self, x: &TaskVector) -> f64 {
        (self.x2 - x).dot(&self.direction) * self.inv_length_sq
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_of_target_point_is_z() {
        let p = AttractorPair::new(
            TaskVector::new(0.1, -0.2, 0.3),
            TaskVector::new(-0.05, 0.02, 0.1),
        )
        .unwrap();
        for z in [-0.3, 0.0, 0.25, 1.0, 1.7] {
            assert!((p.relative_distance(&p.target_point(z)) - z).abs() < 1e-12);
        }
        assert_eq!(p.target_point(0.0), *p.end());
        assert!((p.target_point(1.0) - p.start()).norm() < 1e-15);
    }

    #[test]
    fn degenerate_pair_reads_zero() {
        let x = TaskVector::new(0.1, 0.1, 0.1);
        let p = AttractorPair::new(x, x).unwrap();
        assert!(p.is_degenerate());
        assert_eq!(p.relative_distance(&TaskVector::zeros()), 0.0);
        assert!(AttractorPair::new(TaskVector::new(f64::NAN, 0.0, 0.0), x).is_err());
    }
}
