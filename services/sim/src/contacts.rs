//! Ground-truth fingertip contacts from MuJoCo's contact list.

use nalgebra::{Isometry3, Vector3};

/// The aggregated contact of one fingertip (all MuJoCo contacts of its tip geom).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingertipContact {
    /// Normal-force-weighted contact point (m).
    pub point: Vector3<f64>,
    /// Unit normal pointing out of the fingertip, towards what it touches.
    pub normal: Vector3<f64>,
    /// Total force the fingertip exerts on what it touches (N).
    pub force: Vector3<f64>,
    /// Sum of the normal force magnitudes (N).
    pub normal_force: f64,
    /// Number of MuJoCo contacts aggregated.
    pub count: u32,
}

impl FingertipContact {
    /// The same contact in another frame: `frame` maps that frame's coordinates to the
    /// current ones (e.g. the palm pose in the world).
    pub fn expressed_in(&self, frame: &Isometry3<f64>) -> FingertipContact {
        let inv = frame.inverse();
        FingertipContact {
            point: inv.transform_point(&self.point.into()).coords,
            normal: inv.rotation * self.normal,
            force: inv.rotation * self.force,
            ..*self
        }
    }
}

/// Accumulates MuJoCo contacts of one fingertip.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ContactAccumulator {
    weighted_point: Vector3<f64>,
    weighted_normal: Vector3<f64>,
    force: Vector3<f64>,
    normal_force: f64,
    count: u32,
}

impl ContactAccumulator {
    /// Add one contact: position, outward normal (from the fingertip), force by the fingertip.
    pub(crate) fn add(&mut self, point: Vector3<f64>, normal: Vector3<f64>, force: Vector3<f64>) {
        let fn_ = force.dot(&normal).max(0.0);
        // Weight by normal force; a contact with no force yet still counts geometrically.
        let w = fn_ + 1e-9;
        self.weighted_point += point * w;
        self.weighted_normal += normal * w;
        self.force += force;
        self.normal_force += fn_;
        self.count += 1;
    }

    pub(crate) fn finish(&self) -> Option<FingertipContact> {
        if self.count == 0 {
            return None;
        }
        let w = self.normal_force + 1e-9 * self.count as f64;
        let n = self.weighted_normal.norm();
        Some(FingertipContact {
            point: self.weighted_point / w,
            normal: if n > 0.0 {
                self.weighted_normal / n
            } else {
                Vector3::zeros()
            },
            force: self.force,
            normal_force: self.normal_force,
            count: self.count,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aggregation_weights_by_normal_force() {
        let mut acc = ContactAccumulator::default();
        assert!(acc.finish().is_none());
        acc.add(
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::z(),
            Vector3::new(0.0, 0.0, 3.0),
        );
        acc.add(
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::z(),
            Vector3::new(0.5, 0.0, 1.0),
        );
        let c = acc.finish().expect("two contacts");
        assert!((c.point.x - 0.25).abs() < 1e-6);
        assert_eq!(c.count, 2);
        assert!((c.normal_force - 4.0).abs() < 1e-12);
        assert!((c.force - Vector3::new(0.5, 0.0, 4.0)).norm() < 1e-12);
    }
}
