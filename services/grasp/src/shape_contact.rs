//! Contact frames from the object's known shape, its pose and the hand's forward kinematics
//! (Section VII-D3: "to extract contact frames, we relied on prior knowledge of the object's
//! shape and the robot's forward kinematics"), a contact source the service can use instead
//! of the tactile one.
//!
//! A fingertip is a sphere of radius r about its site (the centre of the tip's distal
//! hemisphere). It touches the object when the site is within r + `tolerance` of the
//! surface; the contact point is the surface point nearest to the site and n̂ points from the
//! fingertip into the object, the convention of [`crate::ContactFrame`].

use nalgebra::{Isometry3, Vector3};

use crate::error::{GraspError, check_finite, check_positive};

/// The object's shape in its own frame (origin at the geometric centre; the cylinder's axis
/// along z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectShape {
    /// A box of the given half extents (m).
    Box {
        /// Half extents along x, y, z (m).
        half: Vector3<f64>,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half its height (m).
        half_height: f64,
    },
}

/// A contact found on the shape, hand frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeContact {
    /// Surface point (m).
    pub point: Vector3<f64>,
    /// Unit normal, from the fingertip into the object.
    pub normal: Vector3<f64>,
    /// Site distance to the surface minus the fingertip radius (m; < 0: pressed in).
    pub gap: f64,
}

impl ObjectShape {
    /// Checks the dimensions (finite, > 0).
    pub fn validated(self) -> Result<ObjectShape, GraspError> {
        let dims: Vec<f64> = match self {
            ObjectShape::Box { half } => half.iter().copied().collect(),
            ObjectShape::Sphere { radius } => vec![radius],
            ObjectShape::Cylinder {
                radius,
                half_height,
            } => vec![radius, half_height],
        };
        check_finite(&dims, || "object shape dimensions".into())?;
        for d in dims {
            check_positive(d, "object shape dimension")?;
        }
        Ok(self)
    }

    /// The surface point nearest to `p` (object frame) and the outward unit normal there.
    pub fn nearest_surface(&self, p: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        match *self {
            ObjectShape::Box { half } => {
                let clamped = Vector3::from_fn(|k, _| p[k].clamp(-half[k], half[k]));
                let out = p - clamped;
                if out.norm() > 1e-12 {
                    return (clamped, out.normalize());
                }
                let mut axis = 0;
                for k in 1..3 {
                    if half[k] - p[k].abs() < half[axis] - p[axis].abs() {
                        axis = k;
                    }
                }
                let sign = if p[axis] >= 0.0 { 1.0 } else { -1.0 };
                let mut q = *p;
                q[axis] = sign * half[axis];
                let mut n = Vector3::zeros();
                n[axis] = sign;
                (q, n)
            }
            ObjectShape::Sphere { radius } => {
                let n = if p.norm() > 1e-12 {
                    p.normalize()
                } else {
                    Vector3::z()
                };
                (n * radius, n)
            }
            ObjectShape::Cylinder {
                radius,
                half_height,
            } => {
                let radial = Vector3::new(p.x, p.y, 0.0);
                let rho = radial.norm();
                let dir = if rho > 1e-12 {
                    radial / rho
                } else {
                    Vector3::x()
                };
                let (side_gap, cap_gap) = (rho - radius, p.z.abs() - half_height);
                let clamped =
                    dir * rho.min(radius) + Vector3::z() * p.z.clamp(-half_height, half_height);
                if side_gap > 0.0 || cap_gap > 0.0 {
                    let out = p - clamped;
                    return (clamped, out.normalize());
                }
                // Inside: the nearer of the side and the cap.
                if -side_gap < -cap_gap {
                    (dir * radius + Vector3::z() * p.z, dir)
                } else {
                    let s = if p.z >= 0.0 { 1.0 } else { -1.0 };
                    (Vector3::new(p.x, p.y, s * half_height), Vector3::z() * s)
                }
            }
        }
    }

    /// The contact of a fingertip whose site is at `site` (hand frame), on the object at
    /// `pose` (object → hand), when the site is within `tip_radius + tolerance` of the
    /// surface; `None` otherwise.
    pub fn fingertip_contact(
        &self,
        pose: &Isometry3<f64>,
        site: &Vector3<f64>,
        tip_radius: f64,
        tolerance: f64,
    ) -> Option<ShapeContact> {
        let local = pose.inverse_transform_point(&(*site).into()).coords;
        let (surface, outward) = self.nearest_surface(&local);
        let inside = (local - surface).dot(&outward) < 0.0;
        let distance = (local - surface).norm() * if inside { -1.0 } else { 1.0 };
        let gap = distance - tip_radius;
        if gap.is_nan() || gap > tolerance {
            return None;
        }
        Some(ShapeContact {
            point: pose.transform_point(&surface.into()).coords,
            normal: -(pose.rotation * outward),
            gap,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    fn pose() -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(0.055, 0.0, 0.035),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        )
    }

    #[test]
    fn a_fingertip_on_the_cuboid_touches_it_and_one_lifted_does_not() {
        let cuboid = ObjectShape::Box {
            half: Vector3::new(0.025, 0.025, 0.045),
        }
        .validated()
        .unwrap();
        // The face towards the fingertips is at palm z = 0.06.
        let c = cuboid
            .fingertip_contact(&pose(), &Vector3::new(0.065, 0.0, 0.0715), 0.012, 0.002)
            .expect("touching");
        assert!((c.point - Vector3::new(0.065, 0.0, 0.06)).norm() < 1e-9);
        assert!(
            (c.normal - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9,
            "into the object"
        );
        assert!((c.gap + 0.0005).abs() < 1e-9);
        assert!(
            cuboid
                .fingertip_contact(&pose(), &Vector3::new(0.065, 0.0, 0.08), 0.012, 0.002)
                .is_none()
        );
    }

    #[test]
    fn sphere_and_cylinder_normals_point_inwards() {
        let ball = ObjectShape::Sphere { radius: 0.03 };
        let c = ball
            .fingertip_contact(
                &Isometry3::identity(),
                &Vector3::new(0.0, 0.041, 0.0),
                0.012,
                0.0,
            )
            .expect("touching");
        assert!((c.normal + Vector3::y()).norm() < 1e-12);
        let can = ObjectShape::Cylinder {
            radius: 0.035,
            half_height: 0.05,
        };
        let c = can
            .fingertip_contact(
                &Isometry3::identity(),
                &Vector3::new(0.046, 0.0, 0.0),
                0.012,
                0.0,
            )
            .expect("touching");
        assert!((c.point - Vector3::new(0.035, 0.0, 0.0)).norm() < 1e-12);
        assert!((c.normal + Vector3::x()).norm() < 1e-12);
        let cap = can
            .fingertip_contact(
                &Isometry3::identity(),
                &Vector3::new(0.0, 0.0, 0.061),
                0.012,
                0.0,
            )
            .expect("cap");
        assert!((cap.normal + Vector3::z()).norm() < 1e-12);
    }

    #[test]
    fn bad_dimensions_are_rejected() {
        assert!(ObjectShape::Sphere { radius: 0.0 }.validated().is_err());
        assert!(
            ObjectShape::Sphere { radius: f64::NAN }
                .validated()
                .is_err()
        );
    }
}
