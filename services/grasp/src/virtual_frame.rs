//! The virtual frame of the paper's ref. \[47\].

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::error::{GraspError, check_finite};

/// Relative tolerance (to the grasp's size) below which a length counts as zero.
const RELATIVE_TOLERANCE: f64 = 1e-9;

/// The virtual frame of the paper's ref. \[47\] (Li, Yin, Tahara & Billard, ICRA 2014): a frame
/// attached to the contact points, in which the grasp (object-level impedance) is expressed.
///
/// Construction used here (positions in the hand frame {N}):
/// - origin o_v = (1/n_f) Σ p_i, the contact centroid;
/// - z_v: the normal of the contacts' best-fit plane (eigenvector of the smallest eigenvalue of
///   the scatter Σ (p_i − o_v)(p_i − o_v)ᵀ), or the plane normal given by the caller; for three
///   fingertips this is the normal of the plane through them, the plane of the paper's planar
///   object motion;
/// - x_v: the projection of (p_k − o_v) onto the plane ⟂ z_v, normalised, for the first contact
///   k whose projection is not negligible (contact 0 in practice, e.g. the thumb);
/// - the sign of z_v (when fitted) makes the contacts run counter-clockwise about z_v: for the
///   first contact j with a non-negligible (x_v × (p_j − o_v))·z_v that product is positive;
/// - y_v = z_v × x_v.
///
/// For collinear contacts without a given plane normal (e.g. an antipodal pair), x_v is the
/// line direction and z_v is completed deterministically from the least-aligned hand axis.
/// Every construction except that collinear fallback commutes with rigid motions of the grasp.
///
/// Rotation R_v = [x_v y_v z_v] (virtual-to-hand) and origin o_v of the virtual frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VirtualFrame {
    origin: Vector3<f64>,
    rotation: Matrix3<f64>,
    plane_from_contacts: bool,
}

impl VirtualFrame {
    /// Build from contact positions alone (plane fitted to the contacts).
    pub fn from_contacts(positions: &[Vector3<f64>]) -> Result<Self, GraspError> {
        let (origin, scale) = centroid_and_scale(positions)?;
        let mut scatter = Matrix3::zeros();
        for p in positions {
            let r = p - origin;
            scatter += r * r.transpose();
        }
        let eig = SymmetricEigen::new(scatter);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let largest = eig.eigenvalues[order[2]];
        let middle = eig.eigenvalues[order[1]];
        if middle <= RELATIVE_TOLERANCE * largest {
            // collinear: x along the line, z completed deterministically
            let x = first_projection(positions, &origin, None, scale)
                .ok_or(GraspError::PlaneUndetermined)?;
            let z = complete_orthogonal(&x);
            return Ok(Self {
                origin,
                rotation: Matrix3::from_columns(&[x, z.cross(&x), z]),
                plane_from_contacts: false,
            });
        }
        let mut z: Vector3<f64> = eig.eigenvectors.column(order[0]).into_owned().normalize();
        let x = first_projection(positions, &origin, Some(&z), scale)
            .ok_or(GraspError::PlaneUndetermined)?;
        for p in positions {
            let s = x.cross(&(p - origin)).dot(&z);
            if s.abs() > RELATIVE_TOLERANCE * scale {
                if s < 0.0 {
                    z = -z;
                }
                break;
            }
        }
        Ok(Self {
            origin,
            rotation: Matrix3::from_columns(&[x, z.cross(&x), z]),
            plane_from_contacts: true,
        })
    }

    /// Build with the plane of motion given by its normal (needed for planar grasps whose
    /// contacts are collinear, e.g. an antipodal pair).
    pub fn with_plane_normal(
        positions: &[Vector3<f64>],
        plane_normal: Vector3<f64>,
    ) -> Result<Self, GraspError> {
        let (origin, scale) = centroid_and_scale(positions)?;
        check_finite(plane_normal.as_slice(), || "plane normal".into())?;
        let norm = plane_normal.norm();
        if norm < 1e-12 {
            return Err(GraspError::ZeroVector {
                what: "plane normal".into(),
            });
        }
        let z = plane_normal / norm;
        let x = first_projection(positions, &origin, Some(&z), scale)
            .unwrap_or_else(|| complete_orthogonal(&z));
        Ok(Self {
            origin,
            rotation: Matrix3::from_columns(&[x, z.cross(&x), z]),
            plane_from_contacts: true,
        })
    }

    /// o_v, the contact centroid (hand frame).
    pub fn origin(&self) -> Vector3<f64> {
        self.origin
    }

    /// R_v = [x_v y_v z_v], virtual-to-hand rotation.
    pub fn rotation(&self) -> &Matrix3<f64> {
        &self.rotation
    }

    /// z_v, the normal of the plane of motion.
    pub fn plane_normal(&self) -> Vector3<f64> {
        self.rotation.column(2).into_owned()
    }

    /// Whether z_v is a genuine plane normal (fitted or given), not the collinear fallback.
    pub fn has_plane(&self) -> bool {
        self.plane_from_contacts
    }
}

fn centroid_and_scale(positions: &[Vector3<f64>]) -> Result<(Vector3<f64>, f64), GraspError> {
    if positions.is_empty() {
        return Err(GraspError::TooFewContacts { got: 0 });
    }
    for (i, p) in positions.iter().enumerate() {
        check_finite(p.as_slice(), || format!("contact {i} position"))?;
    }
    let origin = positions.iter().sum::<Vector3<f64>>() / positions.len() as f64;
    let scale = positions
        .iter()
        .map(|p| (p - origin).norm())
        .fold(0.0, f64::max);
    if scale <= 0.0 {
        return Err(GraspError::PlaneUndetermined);
    }
    Ok((origin, scale))
}

/// Unit projection of the first contact offset that is not negligible, onto the plane ⟂ z.
fn first_projection(
    positions: &[Vector3<f64>],
    origin: &Vector3<f64>,
    z: Option<&Vector3<f64>>,
    scale: f64,
) -> Option<Vector3<f64>> {
    positions.iter().find_map(|p| {
        let mut r = p - origin;
        if let Some(z) = z {
            r -= z * r.dot(z);
        }
        let n = r.norm();
        (n > RELATIVE_TOLERANCE * scale).then(|| r / n)
    })
}

/// A unit vector orthogonal to unit `v`, from the hand axis least aligned with v.
fn complete_orthogonal(v: &Vector3<f64>) -> Vector3<f64> {
    let mut k = 0;
    for j in 1..3 {
        if v[j].abs() < v[k].abs() {
            k = j;
        }
    }
    let a = Vector3::ith(k, 1.0);
    (a - v * a.dot(v)).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_contacts_in_the_xy_plane() {
        let ps = [
            Vector3::new(1.0, 0.0, 0.2),
            Vector3::new(-0.5, 0.8, 0.2),
            Vector3::new(-0.5, -0.8, 0.2),
        ];
        let v = VirtualFrame::from_contacts(&ps).unwrap();
        assert!((v.origin() - Vector3::new(0.0, 0.0, 0.2)).norm() < 1e-12);
        assert!((v.rotation() - Matrix3::identity()).norm() < 1e-9);
        assert!(v.has_plane());
    }

    #[test]
    fn collinear_contacts_need_a_plane_normal() {
        let ps = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(-1.0, 0.0, 0.0)];
        let v = VirtualFrame::from_contacts(&ps).unwrap();
        assert!(!v.has_plane());
        let r = v.rotation();
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        let v = VirtualFrame::with_plane_normal(&ps, Vector3::z()).unwrap();
        assert!(v.has_plane());
        assert!((v.rotation() - Matrix3::identity()).norm() < 1e-12);
    }

    #[test]
    fn commutes_with_rotation() {
        let ps = [
            Vector3::new(0.03, 0.01, 0.0),
            Vector3::new(-0.02, 0.04, 0.01),
            Vector3::new(-0.01, -0.03, -0.01),
        ];
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -1.1, 2.0).into_inner();
        let t = Vector3::new(0.1, -0.2, 0.3);
        let moved: Vec<_> = ps.iter().map(|p| rot * p + t).collect();
        let a = VirtualFrame::from_contacts(&ps).unwrap();
        let b = VirtualFrame::from_contacts(&moved).unwrap();
        assert!((rot * a.rotation() - b.rotation()).norm() < 1e-9);
        assert!((rot * a.origin() + t - b.origin()).norm() < 1e-12);
    }
}
