//! Eq. 28: the contact frame {C_i} = {n̂_i, t̂_i, ô_i} in the hand (palm) frame {N}.
//!
//! Convention. The paper writes n̂_i = R_iᵀ(q_i) f_NN(ρ_i) with "R_i the rotation from {B}_i to
//! {N}". The hand crate's `fingertip_pose(finger, q)` is the pose of the fingertip frame {B}_i
//! IN the palm frame: its rotation R maps fingertip-frame coordinates to palm coordinates,
//! v_N = R v_B. So here n̂_N = R · n̂_B, which is the paper's Eq. 28 with its R_i read as the
//! palm→fingertip rotation (R_paper = Rᵀ); applying Rᵀ to our R would be wrong.
//!
//! Tangents: t̂ is the fingertip's long axis (the capsule axis, pointing to the tip) projected
//! on the contact plane, ô = n̂ × t̂ (falls back to the palmar axis when n̂ is along the axis).
//!
//! Contact point: the network gives only a direction; the point is taken on the fingertip
//! capsule where its outward surface normal equals n̂ᴮ: on the distal hemisphere (exact for a
//! hemisphere contact) when n̂ᴮ has a distal component, else on the cylinder at mid-pad (there
//! the normal does not fix the position along the axis: ±half-length, 10 mm on the Allegro).

use nalgebra::{Isometry3, Unit, Vector3};

use handsync_hand::FingertipCapsule;

/// A contact frame in the palm frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactFrameEstimate {
    /// The contact point (palm frame, m).
    pub point: Vector3<f64>,
    /// n̂ (palm frame).
    pub normal: Unit<Vector3<f64>>,
    /// t̂, completing the frame.
    pub tangent: Unit<Vector3<f64>>,
    /// ô = n̂ × t̂.
    pub bitangent: Unit<Vector3<f64>>,
}

/// The point of `capsule` (fingertip frame) whose outward normal is `normal_b` (see the module
/// docs for the cylinder case).
pub fn contact_point_on_capsule(
    capsule: &FingertipCapsule,
    normal_b: &Unit<Vector3<f64>>,
) -> Vector3<f64> {
    let axis = capsule.axis.into_inner();
    let along = normal_b.dot(&axis);
    if along > 0.0 {
        capsule.center + axis * capsule.half_length + normal_b.into_inner() * capsule.radius
    } else {
        let radial = normal_b.into_inner() - axis * along;
        match Unit::try_new(radial, 1e-9) {
            Some(r) => capsule.center + r.into_inner() * capsule.radius,
            None => capsule.center - axis * capsule.half_length - axis * capsule.radius,
        }
    }
}

/// Eq. 28: n̂_N = R n̂_B with R = `fingertip_pose.rotation`, tangents and the contact point.
#[doc(alias = "Eq. 28")]
pub fn contact_frame_in_palm(
    fingertip_pose: &Isometry3<f64>,
    capsule: &FingertipCapsule,
    normal_b: &Unit<Vector3<f64>>,
) -> ContactFrameEstimate {
    let r = fingertip_pose.rotation;
    let normal = Unit::new_unchecked(r * normal_b.into_inner());
    let axis_n = r * capsule.axis.into_inner();
    let project = |v: Vector3<f64>| Unit::try_new(v - normal.into_inner() * v.dot(&normal), 1e-6);
    let tangent = project(axis_n)
        .or_else(|| project(r * Vector3::x()))
        .or_else(|| project(r * Vector3::y()))
        .unwrap_or_else(|| Unit::new_normalize(normal.cross(&Vector3::x()) + Vector3::z() * 1e-9));
    let bitangent = Unit::new_normalize(normal.cross(&tangent));
    let point =
        fingertip_pose * nalgebra::Point3::from(contact_point_on_capsule(capsule, normal_b));
    ContactFrameEstimate {
        point: point.coords,
        normal,
        tangent,
        bitangent,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};
    use proptest::prelude::*;

    fn capsule() -> FingertipCapsule {
        FingertipCapsule {
            center: Vector3::new(0.0, 0.0, 0.01),
            axis: Vector3::z_axis(),
            radius: 0.012,
            half_length: 0.01,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn frame_is_orthonormal_and_rotates_with_the_fingertip(
            r in -3.0f64..3.0, p in -1.5f64..1.5, y in -3.0f64..3.0,
            nx in -1.0f64..1.0, ny in -1.0f64..1.0, nz in -1.0f64..1.0,
        ) {
            let n_b = Vector3::new(nx, ny, nz);
            prop_assume!(n_b.norm() > 0.1);
            let n_b = Unit::new_normalize(n_b);
            let pose = Isometry3::from_parts(
                Translation3::new(0.1, -0.02, 0.05),
                UnitQuaternion::from_euler_angles(r, p, y),
            );
            let f = contact_frame_in_palm(&pose, &capsule(), &n_b);
            prop_assert!((f.normal.into_inner() - pose.rotation * n_b.into_inner()).norm() < 1e-12);
            prop_assert!(f.normal.dot(&f.tangent).abs() < 1e-9);
            prop_assert!(f.normal.dot(&f.bitangent).abs() < 1e-9);
            prop_assert!((f.normal.cross(&f.tangent) - f.bitangent.into_inner()).norm() < 1e-9);
            // the point lies on the capsule surface (distance to the segment = radius)
            let local = pose.inverse() * nalgebra::Point3::from(f.point);
            let s = local.z - 0.01;
            let d = (local.coords - Vector3::new(0.0, 0.0, 0.01 + s.clamp(-0.01, 0.01))).norm();
            prop_assert!((d - 0.012).abs() < 1e-9);
        }
    }

    #[test]
    fn tangent_follows_the_finger_axis() {
        let f = contact_frame_in_palm(&Isometry3::identity(), &capsule(), &Vector3::x_axis());
        assert!((f.tangent.into_inner() - Vector3::z()).norm() < 1e-12);
        assert!((f.point - Vector3::new(0.012, 0.0, 0.01)).norm() < 1e-12);
    }
}
