//! The `grasp/solve` queryable: one GraspProblem in, one GraspPlan out, statelessly (a fresh
//! planner per query). Every malformed query is answered with INVALID_INPUT and a message.

use handsync_bus::zenoh;
use handsync_grasp::{
    DesiredObjectVelocity, Friction, GraspPlanner, ModelChoice, ObjectTwist, PlannerConfig,
    Stiffness,
};
use handsync_proto::v1 as pb;
use nalgebra::Vector3;
use prost::Message;

use crate::settings::Settings;
use crate::wire::{self, InputError};

/// Answers one query payload (never panics; every failure is an INVALID_INPUT plan).
pub fn answer(payload: Option<&[u8]>, settings: &Settings) -> pb::GraspPlan {
    let Some(bytes) = payload.filter(|b| !b.is_empty()) else {
        return wire::invalid_plan("empty query: expected a handsync.v1.GraspProblem payload");
    };
    if let Err(e) = check_contact_count(bytes) {
        return wire::invalid_plan(format!("query rejected: {e}"));
    }
    let problem = match handsync_bus::decode::<pb::GraspProblem>(bytes) {
        Ok(p) => p,
        Err(e) => return wire::invalid_plan(format!("query rejected: {e}")),
    };
    match solve(&problem, settings) {
        Ok(plan) => plan,
        Err(e) => wire::invalid_plan(format!("query rejected: {e}")),
    }
}

/// Counts the `contacts` (field 2) of a GraspProblem on the wire, without decoding any of
/// them, and refuses more than [`handsync_grasp::MAX_CONTACTS`]: a query with a million
/// contacts costs a scan of its bytes, not a million decoded frames.
pub fn check_contact_count(mut bytes: &[u8]) -> Result<usize, String> {
    use prost::encoding::decode_varint;
    let max = handsync_grasp::MAX_CONTACTS;
    let malformed = |e: &dyn std::fmt::Display| format!("malformed handsync.v1.GraspProblem: {e}");
    let skip = |buf: &mut &[u8], n: u64| -> Result<(), String> {
        let n = usize::try_from(n).map_err(|_| malformed(&"length overflows"))?;
        if n > buf.len() {
            return Err(malformed(&"a field runs past the end"));
        }
        *buf = &buf[n..];
        Ok(())
    };
    let mut contacts = 0;
    while !bytes.is_empty() {
        let key = decode_varint(&mut bytes).map_err(|e| malformed(&e))?;
        let (tag, wire_type) = (key >> 3, key & 7);
        match wire_type {
            0 => {
                decode_varint(&mut bytes).map_err(|e| malformed(&e))?;
            }
            1 => skip(&mut bytes, 8)?,
            2 => {
                let len = decode_varint(&mut bytes).map_err(|e| malformed(&e))?;
                skip(&mut bytes, len)?;
                if tag == 2 {
                    contacts += 1;
                    if contacts > max {
                        return Err(format!(
                            "more than {max} contacts (the planner's limit), refused before decoding"
                        ));
                    }
                }
            }
            5 => skip(&mut bytes, 4)?,
            w => return Err(malformed(&format!("wire type {w} of field {tag}"))),
        }
    }
    Ok(contacts)
}

/// Field conventions of a query (proto3 zero = unset):
/// - `nominal_friction`, `stiffness`, `time_step`: 0 → the service's defaults; negative → invalid;
/// - `normal_error_rad`: taken as given (0 = exact normals);
/// - `model`: UNSPECIFIED → planar for ≤ 3 contacts, spatial for 4+;
/// - `desired_object_velocity`: planar ζ̇_o^d = [ẋ_o, ẏ_o, θ̇_z] in virtual-frame axes (Eq. 17);
///   absent or zero → Eq. 16; a non-zero value with the spatial model is rejected (a Vec3
///   cannot carry the 6-D twist);
/// - contacts: all in one frame (same `frame` string), each IN_CONTACT or UNSPECIFIED with a
///   point and a normal; `finger` optional, echoed in the plan.
fn solve(p: &pb::GraspProblem, settings: &Settings) -> Result<pb::GraspPlan, InputError> {
    let bad = |m: String| InputError::Invalid(m);
    let com = wire::vector(&p.object_com, "object_com")?;
    let mu_n = or_default(
        p.nominal_friction,
        settings.nominal_friction,
        "nominal_friction",
    )?;
    let k = or_default(p.stiffness, settings.stiffness, "stiffness")?;
    let delta = or_default(p.time_step, settings.delta, "time_step")?;
    let friction = Friction::new(mu_n, p.normal_error_rad).map_err(|e| bad(e.to_string()))?;
    let stiffness = Stiffness::isotropic(k).map_err(|e| bad(e.to_string()))?;
    let model = match pb::GraspModel::try_from(p.model) {
        Ok(pb::GraspModel::Unspecified) => ModelChoice::Auto,
        Ok(pb::GraspModel::Planar) => ModelChoice::Planar,
        Ok(pb::GraspModel::Spatial) => ModelChoice::Spatial,
        Err(_) => return Err(bad(format!("unknown grasp model {}", p.model))),
    };
    if let Some(first) = p.contacts.first()
        && let Some((i, c)) = p
            .contacts
            .iter()
            .enumerate()
            .find(|(_, c)| c.frame != first.frame)
    {
        return Err(bad(format!(
            "contact {i} is in frame {:?}, contact 0 in {:?}: one frame for all",
            c.frame, first.frame
        )));
    }
    let mut fingers = Vec::with_capacity(p.contacts.len());
    let mut observations = Vec::with_capacity(p.contacts.len());
    for (i, c) in p.contacts.iter().enumerate() {
        if !wire::in_contact(c)? {
            return Err(bad(format!("contact {i} has status NO_CONTACT")));
        }
        fingers.push(pb::Finger::named(c.finger));
        observations.push(wire::contact_observation(c, &format!("contact {i}"), None)?);
    }
    let zeta = match &p.desired_object_velocity {
        None => Vector3::zeros(),
        Some(_) => wire::vector(&p.desired_object_velocity, "desired_object_velocity")?,
    };
    let mut config = PlannerConfig::new(friction, stiffness);
    config.pyramid = settings.pyramid;
    config.model = model;
    config.delta = delta;
    let velocity = if zeta == Vector3::zeros() {
        DesiredObjectVelocity::Hold
    } else if model.for_contacts(observations.len()) == handsync_grasp::MotionModel::Spatial {
        return Err(bad(
            "desired_object_velocity with the spatial model: GraspProblem's Vec3 cannot carry \
             a 6-D twist; use the planar model or leave it zero"
                .into(),
        ));
    } else {
        DesiredObjectVelocity::Virtual(ObjectTwist::Planar(zeta))
    };
    let mut planner = GraspPlanner::new(config).map_err(|e| bad(e.to_string()))?;
    let out = planner
        .plan(&observations, &com, &velocity)
        .map_err(|e| bad(e.to_string()))?;
    Ok(wire::plan_message(out, &fingers, &[]))
}

fn or_default(value: f64, default: f64, what: &str) -> Result<f64, InputError> {
    if value == 0.0 {
        Ok(default)
    } else if value > 0.0 && value.is_finite() {
        Ok(value)
    } else {
        Err(InputError::Invalid(format!(
            "{what} must be > 0, got {value}"
        )))
    }
}

/// Serves `key` until the queryable closes: decode, solve, reply on the query's key.
pub async fn serve(
    session: &zenoh::Session,
    key: &str,
    settings: &Settings,
    source: &str,
) -> anyhow::Result<()> {
    let queryable = session
        .declare_queryable(key.to_string())
        .await
        .map_err(|e| anyhow::anyhow!("declaring queryable {key}: {e}"))?;
    let mut sequence = 0;
    while let Ok(query) = queryable.recv_async().await {
        let payload = query.payload().map(|p| p.to_bytes());
        let mut plan = answer(payload.as_deref(), settings);
        sequence += 1;
        plan.header = Some(pb::Header {
            stamp_ns: handsync_bus::wall_clock_ns(),
            sequence,
            source: source.to_string(),
            clock: pb::Clock::Wall as i32,
        });
        if plan.status == pb::GraspStatus::InvalidInput as i32 {
            tracing::debug!("grasp/solve: {}", plan.message);
        }
        if let Err(e) = query
            .reply(query.key_expr().clone(), plan.encode_to_vec())
            .await
        {
            tracing::warn!("grasp/solve reply failed: {e}");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn contacts_are_counted_on_the_wire_before_decoding() {
        let contact = pb::ContactFrame {
            frame: "palm".into(),
            ..Default::default()
        };
        let problem = |n: usize| pb::GraspProblem {
            contacts: vec![contact.clone(); n],
            nominal_friction: 0.5,
            object_com: Some(pb::Vec3::default()),
            ..Default::default()
        };
        let max = handsync_grasp::MAX_CONTACTS;
        assert_eq!(check_contact_count(&problem(3).encode_to_vec()), Ok(3));
        assert_eq!(check_contact_count(&problem(max).encode_to_vec()), Ok(max));
        let many = problem(100_000).encode_to_vec();
        let e = check_contact_count(&many).unwrap_err();
        assert!(e.contains("more than 8 contacts"), "{e}");
        let plan = answer(Some(&many), &Settings::default());
        assert_eq!(plan.status, pb::GraspStatus::InvalidInput as i32);
        assert!(
            plan.message.contains("refused before decoding"),
            "{}",
            plan.message
        );
        // Truncated or garbage: a clear error, no panic.
        let good = problem(2).encode_to_vec();
        for cut in 1..good.len() {
            let _ = check_contact_count(&good[..cut]);
        }
        assert!(check_contact_count(&[0x12, 0xff, 0xff, 0xff, 0xff, 0x0f]).is_err());
        assert!(check_contact_count(&[0x0b]).is_err(), "group wire type");
    }

    use super::*;

    fn ring_problem() -> pb::GraspProblem {
        let contacts = (0..3)
            .map(|i| {
                let a = 2.0 * std::f64::consts::PI * i as f64 / 3.0;
                let p = Vector3::new(a.cos(), a.sin(), 0.0) * 0.04;
                let c = handsync_grasp::ContactFrame::from_normal_in_plane(p, -p, Vector3::z())
                    .unwrap();
                wire::contact_frame_message(&c, pb::Finger::Index, "palm")
            })
            .collect();
        pb::GraspProblem {
            contacts,
            object_com: Some(pb::Vec3::default()),
            nominal_friction: 0.5,
            ..Default::default()
        }
    }

    #[test]
    fn ring_is_force_closure_and_garbage_is_invalid() {
        let s = Settings::default();
        let ok = answer(Some(&ring_problem().encode_to_vec()), &s);
        assert_eq!(
            ok.status,
            pb::GraspStatus::ForceClosure as i32,
            "{}",
            ok.message
        );
        assert!((ok.eta - 0.5 / 2f64.sqrt()).abs() < 1e-6);
        for bad in [None, Some(&[0xffu8, 0xff, 0xff][..])] {
            assert_eq!(answer(bad, &s).status, pb::GraspStatus::InvalidInput as i32);
        }
        let mut p = ring_problem();
        p.object_com = None;
        let r = answer(Some(&p.encode_to_vec()), &s);
        assert!(r.message.contains("object_com"), "{}", r.message);
        let mut p = ring_problem();
        p.stiffness = -1.0;
        assert_eq!(
            answer(Some(&p.encode_to_vec()), &s).status,
            pb::GraspStatus::InvalidInput as i32
        );
        let mut p = ring_problem();
        p.contacts[2].frame = "world".into();
        assert!(
            answer(Some(&p.encode_to_vec()), &s)
                .message
                .contains("one frame")
        );
        let mut p = ring_problem();
        p.model = pb::GraspModel::Spatial as i32;
        p.desired_object_velocity = Some(pb::Vec3 {
            x: 0.01,
            y: 0.0,
            z: 0.0,
        });
        assert!(
            answer(Some(&p.encode_to_vec()), &s)
                .message
                .contains("6-D twist")
        );
    }
}
