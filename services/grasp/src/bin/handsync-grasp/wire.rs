//! Protobuf ↔ library: contact frames, vectors, matrices and plans, validated at the boundary.

use handsync_bus::finger_chunk;
#[cfg(test)]
use handsync_grasp::ContactFrame;
use handsync_grasp::{
    ContactObservation, ContactReading, GraspOutcome, NoForceClosureReason, PlanOutput, StreamPlan,
};
use handsync_proto::v1 as pb;
use nalgebra::{DMatrix, UnitQuaternion, Vector3};

/// Why a message (or part of one) was not used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error("{0} is missing")]
    Missing(String),
    #[error("{0} is not finite")]
    NonFinite(String),
    #[error("{0}")]
    Invalid(String),
}

/// A `Vec3` field that must be present and finite.
pub fn vector(v: &Option<pb::Vec3>, what: &str) -> Result<Vector3<f64>, InputError> {
    v.as_ref()
        .ok_or_else(|| InputError::Missing(what.into()))?
        .vector()
        .ok_or_else(|| InputError::NonFinite(what.into()))
}

/// A `Quat` field that may be absent but, when present, must be a rotation.
pub fn rotation(
    q: &Option<pb::Quat>,
    what: &str,
) -> Result<Option<UnitQuaternion<f64>>, InputError> {
    let Some(q) = q else { return Ok(None) };
    q.unit()
        .map(Some)
        .ok_or_else(|| InputError::Invalid(format!("{what} is not a rotation ({q:?})")))
}

/// Row-major copy of a matrix, so anyone can audit the LP.
pub fn matrix(m: &DMatrix<f64>) -> pb::Matrix {
    let mut data = Vec::with_capacity(m.len());
    for r in 0..m.nrows() {
        data.extend(m.row(r).iter().copied());
    }
    pb::Matrix {
        rows: m.nrows() as u32,
        cols: m.ncols() as u32,
        data,
    }
}

/// Whether a contact message reports a contact. `IN_CONTACT` does; `NO_CONTACT` does not;
/// `UNSPECIFIED` counts as a contact exactly when a normal is given.
pub fn in_contact(c: &pb::ContactFrame) -> Result<bool, InputError> {
    match pb::ContactStatus::try_from(c.status) {
        Ok(pb::ContactStatus::InContact) => Ok(true),
        Ok(pb::ContactStatus::NoContact) => Ok(false),
        Ok(pb::ContactStatus::Unspecified) => Ok(c.normal.is_some()),
        Err(_) => Err(InputError::Invalid(format!(
            "unknown contact status {}",
            c.status
        ))),
    }
}

/// A proto contact frame as a library reading. The normal is required, the point optional
/// (the service's fingertip FK stands in for a missing one); t̂ and ô come both or not at all
/// (then the planner completes the frame). Unit length, orthogonality and handedness of a full
/// frame are checked by `ContactFrame::new` when the problem is built.
pub fn contact_reading(c: &pb::ContactFrame, what: &str) -> Result<ContactReading, InputError> {
    let normal = vector(&c.normal, &format!("{what} normal"))?;
    let point = match &c.point {
        Some(_) => Some(vector(&c.point, &format!("{what} point"))?),
        None => None,
    };
    let tangents = match (&c.tangent, &c.bitangent) {
        (None, None) => None,
        (Some(_), Some(_)) => Some((
            vector(&c.tangent, &format!("{what} tangent"))?,
            vector(&c.bitangent, &format!("{what} bitangent"))?,
        )),
        _ => {
            return Err(InputError::Invalid(format!(
                "{what}: tangent and bitangent must be given together"
            )));
        }
    };
    Ok(ContactReading {
        point,
        normal,
        tangents,
    })
}

/// A proto contact frame as a library observation ([`contact_reading`]); the point is
/// required unless `fallback_point` supplies one.
pub fn contact_observation(
    c: &pb::ContactFrame,
    what: &str,
    fallback_point: Option<Vector3<f64>>,
) -> Result<ContactObservation, InputError> {
    contact_reading(c, what)?
        .observation(fallback_point)
        .ok_or_else(|| InputError::Missing(format!("{what} point")))
}

/// A library contact frame as a proto message (full frame: point, n̂, t̂, ô); the reverse of
/// [`contact_observation`], used by the tests.
#[cfg(test)]
pub fn contact_frame_message(c: &ContactFrame, f: pb::Finger, frame: &str) -> pb::ContactFrame {
    pb::ContactFrame {
        header: None,
        finger: f as i32,
        status: pb::ContactStatus::InContact as i32,
        point: Some(pb::Vec3::from(&c.position())),
        normal: Some(pb::Vec3::from(&c.normal())),
        tangent: Some(pb::Vec3::from(&c.tangent())),
        bitangent: Some(pb::Vec3::from(&c.other_tangent())),
        frame: frame.to_string(),
        force: 0.0,
    }
}

/// Finger names for messages: `index`, `thumb`, or `contact 2` when unnamed.
pub fn finger_name(fingers: &[Option<pb::Finger>], i: usize) -> String {
    match fingers.get(i).copied().flatten() {
        Some(f) => finger_chunk(f).to_string(),
        None => format!("contact {i}"),
    }
}

/// A plan that carries only a refusal: INVALID_INPUT and why.
pub fn invalid_plan(message: impl Into<String>) -> pb::GraspPlan {
    pb::GraspPlan {
        status: pb::GraspStatus::InvalidInput as i32,
        message: message.into(),
        ..Default::default()
    }
}

/// The plan message of one solve. `fingers[i]` names contact i; every contact of the grasp is
/// coupled (FingerPlan.coupled).
///
/// `fingertips[i]`, when known, is finger i's fingertip position from the hand's FK (anchored
/// while the contact lasts, see the library's `Anchors`): the point the controller drives (its x in
/// Eq. 7), a fingertip radius away from the contact point on the surface. The attractors are
/// then expressed for that point: x⁽¹⁾ = the fingertip at the contact, x⁽²⁾ = x⁽¹⁾ + (x⁽²⁾ − p_i) with the Eq. 16/17 offset computed at the contact point
/// p_i. (Attractors at p_i itself would ask the controller to push the fingertip's centre onto
/// the surface point: αᵢ far above 1 from the first cycle.)
pub fn plan_message(
    out: &PlanOutput,
    fingers: &[Option<pb::Finger>],
    fingertips: &[Option<Vector3<f64>>],
) -> pb::GraspPlan {
    let mut plan = pb::GraspPlan {
        grasp_matrix: Some(matrix(&out.grasp_matrix)),
        friction_matrix: Some(matrix(&out.friction_matrix)),
        solve_time_us: out.elapsed.as_secs_f64() * 1e6,
        ..Default::default()
    };
    let model = match out.motion {
        handsync_grasp::MotionModel::Planar => "planar",
        handsync_grasp::MotionModel::Spatial => "spatial",
    };
    let eq = if out.manipulation { "Eq. 17" } else { "Eq. 16" };
    match &out.outcome {
        GraspOutcome::ForceClosure { eta, .. } => {
            plan.status = pb::GraspStatus::ForceClosure as i32;
            plan.eta = *eta;
            plan.message = format!("force closure ({model}, x2 by {eq})");
            plan.fingers = out
                .contacts
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    let x1 = fingertips.get(i).copied().flatten().unwrap_or(c.x1);
                    pb::FingerPlan {
                        finger: fingers.get(i).copied().flatten().map_or(0, |f| f as i32),
                        x1: Some(pb::Vec3::from(&x1)),
                        x2: Some(pb::Vec3::from(&(x1 + (c.x2 - c.x1)))),
                        lambda: Some(pb::Vec3::from(&c.lambda)),
                        coupled: true,
                    }
                })
                .collect();
        }
        GraspOutcome::NoForceClosure { reason, contacts } => {
            plan.status = pb::GraspStatus::NoForceClosure as i32;
            let names: Vec<String> = contacts.iter().map(|&i| finger_name(fingers, i)).collect();
            plan.message = match reason {
                NoForceClosureReason::ZeroMargin { eta } => format!(
                    "no force closure ({model}): eta = {eta:.3e}; on the friction-cone boundary: {}",
                    names.join(", ")
                ),
                NoForceClosureReason::GraspMatrixRankDeficient { rank, required } => format!(
                    "no force closure ({model}): grasp matrix rank {rank} < {required}; contacts {}",
                    names.join(", ")
                ),
            };
        }
        GraspOutcome::SolverFailure(status) => {
            plan.status = pb::GraspStatus::SolverFailure as i32;
            plan.message = format!("clarabel stopped with {status:?}");
        }
    }
    plan
}

/// The plan message of one re-solve of the plan stream: the LP's plan over the grasp's fingers,
/// the detached fingers' uncoupled plans, then the stream's notes.
pub fn stream_plan_message(plan: &StreamPlan) -> pb::GraspPlan {
    let (output, fingers, fingertips, detached, notes) = match plan {
        StreamPlan::Invalid(why) => return invalid_plan(why.clone()),
        StreamPlan::Solved {
            output,
            fingers,
            fingertips,
            detached,
            notes,
        } => (output, fingers, fingertips, detached, notes),
    };
    let named: Vec<_> = fingers.iter().map(|&f| Some(pb::Finger::from(f))).collect();
    let mut msg = plan_message(output, &named, fingertips);
    msg.fingers.extend(detached.iter().map(|d| pb::FingerPlan {
        finger: pb::Finger::from(d.finger) as i32,
        x1: Some(pb::Vec3::from(&d.x1)),
        x2: Some(pb::Vec3::from(&d.x2)),
        lambda: Some(pb::Vec3::default()),
        coupled: false,
    }));
    for n in notes {
        msg.message.push_str("; ");
        msg.message.push_str(n);
    }
    msg
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg() -> pb::ContactFrame {
        pb::ContactFrame {
            finger: pb::Finger::Thumb as i32,
            status: pb::ContactStatus::InContact as i32,
            point: Some(pb::Vec3 {
                x: 0.03,
                y: 0.0,
                z: 0.0,
            }),
            normal: Some(pb::Vec3 {
                x: -1.0,
                y: 0.0,
                z: 0.0,
            }),
            frame: "palm".into(),
            ..Default::default()
        }
    }

    #[test]
    fn contact_round_trip_keeps_the_frame() {
        let lib =
            ContactFrame::from_normal(Vector3::new(0.01, 0.02, 0.03), Vector3::new(1.0, 2.0, 0.5))
                .unwrap();
        let m = contact_frame_message(&lib, pb::Finger::Index, "palm");
        let o = contact_observation(&m, "c", None).unwrap();
        let back = ContactFrame::new(
            o.position,
            o.normal,
            o.tangents.unwrap().0,
            o.tangents.unwrap().1,
        )
        .unwrap();
        assert!((back.rotation() - lib.rotation()).norm() < 1e-15);
        assert_eq!(back.position(), lib.position());
    }

    #[test]
    fn missing_or_partial_fields_are_rejected() {
        let mut m = msg();
        m.normal = None;
        assert_eq!(
            contact_observation(&m, "thumb", None),
            Err(InputError::Missing("thumb normal".into()))
        );
        let mut m = msg();
        m.point = None;
        assert!(contact_observation(&m, "thumb", None).is_err());
        let fk = Vector3::new(0.1, 0.2, 0.3);
        assert_eq!(
            contact_observation(&m, "thumb", Some(fk)).unwrap().position,
            fk
        );
        let mut m = msg();
        m.tangent = Some(pb::Vec3::default());
        assert!(matches!(
            contact_observation(&m, "thumb", None),
            Err(InputError::Invalid(_))
        ));
        let mut m = msg();
        m.point = Some(pb::Vec3 {
            x: f64::NAN,
            y: 0.0,
            z: 0.0,
        });
        assert!(matches!(
            contact_observation(&m, "thumb", None),
            Err(InputError::NonFinite(_))
        ));
    }

    #[test]
    fn status_and_finger_mapping() {
        let mut m = msg();
        assert_eq!(in_contact(&m), Ok(true));
        m.status = pb::ContactStatus::NoContact as i32;
        assert_eq!(in_contact(&m), Ok(false));
        m.status = 0;
        assert_eq!(in_contact(&m), Ok(true));
        m.normal = None;
        assert_eq!(in_contact(&m), Ok(false));
        m.status = 9;
        assert!(in_contact(&m).is_err());
    }

    #[test]
    fn matrices_are_row_major() {
        let m = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let p = matrix(&m);
        assert_eq!((p.rows, p.cols), (2, 3));
        assert_eq!(p.data, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    }
}
