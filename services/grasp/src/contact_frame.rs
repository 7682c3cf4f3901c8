//! Contact frames {C_i} = {n̂_i, t̂_i, ô_i} (Section VI-A6).
//!
//! All vectors are expressed in the hand (root) frame {N}. n̂ is the unit contact normal
//! directed toward (into) the object; t̂ and ô span the tangent plane. The frame is
//! right-handed: n̂ × t̂ = ô. Contact forces λ_i = [f_n, f_t, f_o] are expressed in this frame,
//! so R_i = [n̂ t̂ ô] maps them into the hand frame (f = R_i λ_i).

use nalgebra::{Matrix3, Vector3};

use crate::error::{GraspError, check_finite};

/// Tolerance for unit length and orthogonality of user-supplied frames.
pub const FRAME_TOLERANCE: f64 = 1e-6;

/// Below this length a direction counts as zero.
const MIN_DIRECTION_NORM: f64 = 1e-9;

/// One validated contact: its point on the object surface and its frame {n̂, t̂, ô}.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactFrame {
    position: Vector3<f64>,
    rotation: Matrix3<f64>,
}

impl ContactFrame {
    /// A contact from a fully specified frame. Rejects NaN/inf, non-unit axes (tolerance
    /// [`FRAME_TOLERANCE`]), non-orthogonal axes and left-handed frames.
    pub fn new(
        position: Vector3<f64>,
        normal: Vector3<f64>,
        tangent: Vector3<f64>,
        other: Vector3<f64>,
    ) -> Result<Self, GraspError> {
        check_finite(position.as_slice(), || "contact position".into())?;
        check_finite(normal.as_slice(), || "contact normal".into())?;
        check_finite(tangent.as_slice(), || "contact tangent t".into())?;
        check_finite(other.as_slice(), || "contact tangent o".into())?;
        if normal.norm() < MIN_DIRECTION_NORM {
            return Err(GraspError::ZeroVector {
                what: "contact normal".into(),
            });
        }
        for (axis, v) in [("n", &normal), ("t", &tangent), ("o", &other)] {
            let norm = v.norm();
            if (norm - 1.0).abs() > FRAME_TOLERANCE {
                return Err(GraspError::NotUnit { axis, norm });
            }
        }
        for (a, va, b, vb) in [
            ("n", &normal, "t", &tangent),
            ("n", &normal, "o", &other),
            ("t", &tangent, "o", &other),
        ] {
            let dot = va.dot(vb);
            if dot.abs() > FRAME_TOLERANCE {
                return Err(GraspError::NotOrthogonal { a, b, dot });
            }
        }
        if normal.cross(&tangent).dot(&other) < 0.0 {
            return Err(GraspError::LeftHanded);
        }
        Ok(Self {
            position,
            rotation: Matrix3::from_columns(&[normal, tangent, other]),
        })
    }

    /// A contact from its normal alone; t̂, ô are completed deterministically:
    /// n̂ = normal/‖normal‖; the reference axis a is the hand-frame axis e_k with the smallest
    /// |n̂·e_k| (lowest k on ties); t̂ = (a − (a·n̂)n̂)/‖·‖; ô = n̂ × t̂.
    /// The completion is a function of n̂ only (not rotation-equivariant: rotate a whole grasp by
    /// rotating its frames, see [`ContactFrame::rotated`]).
    pub fn from_normal(position: Vector3<f64>, normal: Vector3<f64>) -> Result<Self, GraspError> {
        let n = unit_normal(&position, &normal)?;
        let mut k = 0;
        for j in 1..3 {
            if n[j].abs() < n[k].abs() {
                k = j;
            }
        }
        let a = Vector3::ith(k, 1.0);
        let t = (a - n * a.dot(&n)).normalize();
        Ok(Self::from_orthonormal(position, n, t))
    }

    /// A contact for planar motion: ô is the plane normal projected onto the tangent plane and
    /// t̂ = ô × n̂, so for a normal lying in the plane of motion t̂ is the in-plane tangent and
    /// ô the plane normal. Fails if the normal is parallel to the plane normal.
    pub fn from_normal_in_plane(
        position: Vector3<f64>,
        normal: Vector3<f64>,
        plane_normal: Vector3<f64>,
    ) -> Result<Self, GraspError> {
        let n = unit_normal(&position, &normal)?;
        check_finite(plane_normal.as_slice(), || "plane normal".into())?;
        let o = plane_normal - n * plane_normal.dot(&n);
        if o.norm() < MIN_DIRECTION_NORM {
            return Err(GraspError::ZeroVector {
                what: "plane normal projected on the contact tangent plane".into(),
            });
        }
        let o = o.normalize();
        let t = o.cross(&n);
        Ok(Self::from_orthonormal(position, n, t))
    }

    fn from_orthonormal(position: Vector3<f64>, n: Vector3<f64>, t: Vector3<f64>) -> Self {
        let o = n.cross(&t);
        Self {
            position,
            rotation: Matrix3::from_columns(&[n, t, o]),
        }
    }

    /// The contact point x_i^(1) on the object surface (hand frame).
    pub fn position(&self) -> Vector3<f64> {
        self.position
    }

    /// n̂: unit normal toward the object.
    pub fn normal(&self) -> Vector3<f64> {
        self.rotation.column(0).into_owned()
    }

    /// t̂: first tangent.
    pub fn tangent(&self) -> Vector3<f64> {
        self.rotation.column(1).into_owned()
    }

    /// ô = n̂ × t̂: second tangent.
    pub fn other_tangent(&self) -> Vector3<f64> {
        self.rotation.column(2).into_owned()
    }

    /// R_i = [n̂ t̂ ô]: contact-to-hand rotation (hand-frame force f = R_i λ_i).
    pub fn rotation(&self) -> &Matrix3<f64> {
        &self.rotation
    }

    /// The same contact after the rigid motion x ↦ R x + p (frame axes rotate with it).
    pub fn rotated(&self, rotation: &Matrix3<f64>, translation: &Vector3<f64>) -> Self {
        Self {
            position: rotation * self.position + translation,
            rotation: rotation * self.rotation,
        }
    }
}

fn unit_normal(position: &Vector3<f64>, normal: &Vector3<f64>) -> Result<Vector3<f64>, GraspError> {
    check_finite(position.as_slice(), || "contact position".into())?;
    check_finite(normal.as_slice(), || "contact normal".into())?;
    let norm = normal.norm();
    if norm < MIN_DIRECTION_NORM {
        return Err(GraspError::ZeroVector {
            what: "contact normal".into(),
        });
    }
    Ok(normal / norm)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_orthonormal_right_handed(c: &ContactFrame) {
        let r = c.rotation();
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn completion_from_normal_is_orthonormal_and_keeps_the_normal() {
        for n in [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, -2.0),
            Vector3::new(0.3, -0.4, 0.5),
            Vector3::new(1.0, 1.0, 1.0),
        ] {
            let c = ContactFrame::from_normal(Vector3::zeros(), n).unwrap();
            assert_orthonormal_right_handed(&c);
            assert!((c.normal() - n.normalize()).norm() < 1e-12);
            let again = ContactFrame::from_normal(Vector3::zeros(), n).unwrap();
            assert_eq!(c, again, "completion must be deterministic");
        }
    }

    #[test]
    fn in_plane_completion_puts_tangent_in_the_plane() {
        let z = Vector3::z();
        let c =
            ContactFrame::from_normal_in_plane(Vector3::zeros(), Vector3::new(0.6, 0.8, 0.0), z)
                .unwrap();
        assert_orthonormal_right_handed(&c);
        assert!(c.tangent().z.abs() < 1e-12);
        assert!((c.other_tangent() - z).norm() < 1e-12);
    }

    #[test]
    fn rejects_bad_frames() {
        let p = Vector3::zeros();
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        assert!(ContactFrame::new(p, x, y, z).is_ok());
        assert_eq!(ContactFrame::new(p, x, z, y), Err(GraspError::LeftHanded));
        assert!(matches!(
            ContactFrame::new(p, x * 2.0, y, z),
            Err(GraspError::NotUnit { axis: "n", .. })
        ));
        assert!(matches!(
            ContactFrame::new(p, x, (x + y).normalize(), z),
            Err(GraspError::NotOrthogonal { .. })
        ));
        assert!(matches!(
            ContactFrame::from_normal(p, Vector3::zeros()),
            Err(GraspError::ZeroVector { .. })
        ));
        assert!(matches!(
            ContactFrame::from_normal(Vector3::new(f64::NAN, 0.0, 0.0), x),
            Err(GraspError::NonFinite { .. })
        ));
        assert!(matches!(
            ContactFrame::from_normal(p, Vector3::new(f64::INFINITY, 0.0, 0.0)),
            Err(GraspError::NonFinite { .. })
        ));
        assert!(matches!(
            ContactFrame::from_normal_in_plane(p, z, z),
            Err(GraspError::ZeroVector { .. })
        ));
    }
}
