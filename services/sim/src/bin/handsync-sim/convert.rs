//! Conversions between the plant library's types and the handsync.v1 messages.

use handsync_hand::Finger as HandFinger;
use handsync_proto::v1 as pb;
use handsync_sim::{Disturbance, FingertipContact, PENDULUM_MASS_FRACTION};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};

/// Name of the frame every vector the sim publishes is expressed in.
pub const PALM_FRAME: &str = "palm";

fn to_vector(v: &Option<pb::Vec3>) -> Vector3<f64> {
    v.as_ref()
        .map_or_else(Vector3::zeros, |v| Vector3::new(v.x, v.y, v.z))
}

fn model_finger(f: i32) -> Result<HandFinger, String> {
    pb::Finger::hand_of(f)
        .ok_or_else(|| format!("finger {f} is not one of index, middle, ring, thumb"))
}

/// What a Disturbance message asks the plant to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DisturbanceRequest {
    Apply(Disturbance),
    /// DISTURBANCE_KIND_CLEAR: end every active disturbance.
    Clear,
}

/// Maps a Disturbance message to the library's disturbance API. Forces and displacements:
/// forces in the sim's world frame (z up; a message in the `palm` frame is turned by
/// `palm_to_world`), displacements in the object frame, as the library takes them.
/// `mass_fraction` 0 (unset) means the paper's 20 %.
pub fn disturbance(
    m: &pb::Disturbance,
    palm_to_world: &UnitQuaternion<f64>,
) -> Result<DisturbanceRequest, String> {
    use pb::DisturbanceKind as K;
    let kind = K::try_from(m.kind).map_err(|_| format!("unknown disturbance kind {}", m.kind))?;
    let force = match m.frame.as_str() {
        "" | "world" => to_vector(&m.vector),
        "palm" => palm_to_world * to_vector(&m.vector),
        other => {
            return Err(format!(
                "disturbance frame {other:?}: expected world or palm"
            ));
        }
    };
    let v = to_vector(&m.vector);
    let d = match kind {
        K::Unspecified => return Err("disturbance kind is unspecified".into()),
        K::Clear => return Ok(DisturbanceRequest::Clear),
        K::BlockFinger => Disturbance::BlockFinger {
            finger: model_finger(m.finger)?,
            duration_s: m.duration_s,
        },
        K::PushObject => Disturbance::PushObject {
            force,
            duration_s: m.duration_s,
        },
        K::PullFinger => Disturbance::PullFinger {
            finger: model_finger(m.finger)?,
            force,
            duration_s: m.duration_s,
        },
        K::HangPendulum => Disturbance::HangPendulum {
            mass_fraction: if m.mass_fraction == 0.0 {
                PENDULUM_MASS_FRACTION
            } else {
                m.mass_fraction
            },
        },
        K::ShiftMass => Disturbance::ShiftMass { displacement: v },
    };
    d.validate()?;
    Ok(DisturbanceRequest::Apply(d))
}

/// A unit tangent t̂ ⟂ n̂ and ô = n̂ × t̂: t̂ is the palm axis least aligned with n̂, made
/// orthogonal to it (deterministic, continuous while n̂ stays away from the switch).
pub fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let a = if n.x.abs() <= n.y.abs() && n.x.abs() <= n.z.abs() {
        Vector3::x()
    } else if n.y.abs() <= n.z.abs() {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let t = (a - n * n.dot(&a)).normalize();
    (t, n.cross(&t))
}

/// A ground-truth ContactFrame (palm frame) of one finger from the plant's aggregated contact.
/// In contact means a positive normal force; `normal` points out of the fingertip toward what
/// it touches (the object), `force` is the normal force magnitude (N).
pub fn contact_frame(finger: HandFinger, c: Option<&FingertipContact>) -> pb::ContactFrame {
    let mut m = pb::ContactFrame {
        finger: pb::Finger::from(finger) as i32,
        frame: PALM_FRAME.into(),
        status: pb::ContactStatus::NoContact as i32,
        ..Default::default()
    };
    if let Some(c) = c.filter(|c| c.normal_force > 0.0 && c.normal.norm() > 0.5) {
        let (t, o) = tangent_basis(&c.normal);
        m.status = pb::ContactStatus::InContact as i32;
        m.point = Some(pb::Vec3::from(&c.point));
        m.normal = Some(pb::Vec3::from(&c.normal));
        m.tangent = Some(pb::Vec3::from(&t));
        m.bitangent = Some(pb::Vec3::from(&o));
        m.force = c.normal_force;
    }
    m
}

/// Object pose in the palm frame and its twist relative to the palm (palm coordinates).
pub fn object_state(
    name: &str,
    pose_palm: &Isometry3<f64>,
    twist: (Vector3<f64>, Vector3<f64>),
) -> pb::ObjectState {
    pb::ObjectState {
        header: None,
        name: name.into(),
        position: Some(pb::Vec3::from(&pose_palm.translation.vector)),
        orientation: Some(pb::Quat::from(&pose_palm.rotation)),
        linear_velocity: Some(pb::Vec3::from(&twist.0)),
        angular_velocity: Some(pb::Vec3::from(&twist.1)),
        frame: PALM_FRAME.into(),
    }
}

/// Simulated seconds → header nanoseconds (sim clock).
pub fn sim_ns(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disturbance_kinds_map_to_the_library() {
        let m = pb::Disturbance {
            kind: pb::DisturbanceKind::BlockFinger as i32,
            finger: pb::Finger::Ring as i32,
            duration_s: 2.0,
            ..Default::default()
        };
        assert_eq!(
            disturbance(&m, &UnitQuaternion::identity()),
            Ok(DisturbanceRequest::Apply(Disturbance::BlockFinger {
                finger: HandFinger::Ring,
                duration_s: 2.0
            }))
        );
        let m = pb::Disturbance {
            kind: pb::DisturbanceKind::HangPendulum as i32,
            ..Default::default()
        };
        assert_eq!(
            disturbance(&m, &UnitQuaternion::identity()),
            Ok(DisturbanceRequest::Apply(Disturbance::HangPendulum {
                mass_fraction: 0.2
            }))
        );
        let m = pb::Disturbance {
            kind: pb::DisturbanceKind::PushObject as i32,
            vector: Some([1.0, 0.0, 0.0].into()),
            duration_s: 0.1,
            ..Default::default()
        };
        assert!(matches!(
            disturbance(&m, &UnitQuaternion::identity()),
            Ok(DisturbanceRequest::Apply(Disturbance::PushObject { .. }))
        ));
        let clear = pb::Disturbance {
            kind: pb::DisturbanceKind::Clear as i32,
            ..Default::default()
        };
        assert_eq!(
            disturbance(&clear, &UnitQuaternion::identity()),
            Ok(DisturbanceRequest::Clear)
        );
    }

    #[test]
    fn a_palm_frame_force_is_turned_into_the_world_frame() {
        let mut m = pb::Disturbance {
            kind: pb::DisturbanceKind::PullFinger as i32,
            finger: pb::Finger::Thumb as i32,
            vector: Some([1.0, 0.0, 0.0].into()),
            duration_s: 0.2,
            frame: "palm".into(),
            ..Default::default()
        };
        let palm = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let Ok(DisturbanceRequest::Apply(Disturbance::PullFinger { force, .. })) =
            disturbance(&m, &palm)
        else {
            panic!("a pull");
        };
        assert!((force - Vector3::y()).norm() < 1e-12, "{force:?}");
        m.frame = "object".into();
        assert!(disturbance(&m, &palm).is_err());
    }

    #[test]
    fn bad_disturbances_are_errors() {
        let no_finger = pb::Disturbance {
            kind: pb::DisturbanceKind::PullFinger as i32,
            duration_s: 1.0,
            ..Default::default()
        };
        assert!(disturbance(&no_finger, &UnitQuaternion::identity()).is_err());
        let no_duration = pb::Disturbance {
            kind: pb::DisturbanceKind::BlockFinger as i32,
            finger: pb::Finger::Index as i32,
            ..Default::default()
        };
        assert!(disturbance(&no_duration, &UnitQuaternion::identity()).is_err());
        for kind in [0, 99] {
            let m = pb::Disturbance {
                kind,
                ..Default::default()
            };
            assert!(
                disturbance(&m, &UnitQuaternion::identity()).is_err(),
                "kind {kind}"
            );
        }
    }

    #[test]
    fn tangent_basis_is_orthonormal_and_right_handed() {
        for n in [
            Vector3::x(),
            -Vector3::z(),
            Vector3::new(0.3, -0.8, 0.52).normalize(),
        ] {
            let (t, o) = tangent_basis(&n);
            assert!(t.dot(&n).abs() < 1e-12 && o.dot(&n).abs() < 1e-12);
            assert!((t.norm() - 1.0).abs() < 1e-12 && (o.norm() - 1.0).abs() < 1e-12);
            assert!((n.cross(&t) - o).norm() < 1e-12);
        }
    }

    #[test]
    fn no_force_means_no_contact() {
        let m = contact_frame(HandFinger::Thumb, None);
        assert_eq!(m.status, pb::ContactStatus::NoContact as i32);
        assert_eq!(m.finger, pb::Finger::Thumb as i32);
        assert_eq!(m.frame, "palm");
        let c = FingertipContact {
            point: Vector3::new(0.1, 0.0, 0.05),
            normal: Vector3::z(),
            force: Vector3::new(0.0, 0.0, 2.0),
            normal_force: 2.0,
            count: 1,
        };
        let m = contact_frame(HandFinger::Index, Some(&c));
        assert_eq!(m.status, pb::ContactStatus::InContact as i32);
        assert_eq!(m.force, 2.0);
        let touching = FingertipContact {
            normal_force: 0.0,
            ..c
        };
        assert_eq!(
            contact_frame(HandFinger::Index, Some(&touching)).status,
            pb::ContactStatus::NoContact as i32
        );
    }

    #[test]
    fn sim_stamps() {
        assert_eq!(sim_ns(0.0), 0);
        assert_eq!(sim_ns(0.001), 1_000_000);
        assert_eq!(sim_ns(12.345), 12_345_000_000);
    }
}
