//! The re-solve loop: on each new contact set (at most once per period, the tactile rate) build
//! the grasp from the fingers in contact, solve it with the in-place planner and publish the
//! plan; when contact messages stop for longer than `stale_after`, republish the last plan
//! with `stale = true` once per period.

use std::time::Instant;

use handsync_bus::{Node, Qos, finger_chunk};
use handsync_grasp::{ContactObservation, DesiredObjectVelocity, GraspPlanner};
use handsync_proto::v1 as pb;
use nalgebra::Vector3;

use crate::inputs::{GoalSample, Inputs, ObjectSample, Shared};
use crate::settings::Settings;
use crate::wire;
use handsync_grasp::Anchors;

pub async fn run(node: &Node, shared: &Shared, settings: Settings) -> anyhow::Result<()> {
    let publisher = node
        .publisher::<pb::GraspPlan>(&node.keys().grasp_plan(), Qos::Reliable)
        .await?;
    let mut planner = GraspPlanner::new(settings.planner_config()?)?;
    let mut anchors = Anchors::default();
    let mut last_plan: Option<pb::GraspPlan> = None;
    let mut last_publish: Option<Instant> = None;
    let mut stale = false;
    let mut detail = String::new();
    loop {
        tokio::select! {
            _ = shared.wake.notified() => {}
            _ = tokio::time::sleep(settings.period) => {}
        }
        if let Some(t) = last_publish {
            let since = t.elapsed();
            if since < settings.period {
                tokio::time::sleep(settings.period - since).await;
            }
        }
        let now = Instant::now();
        let snapshot = match shared.inputs.lock() {
            Ok(mut i) => {
                let s = i.clone();
                i.new_contacts = false;
                s
            }
            Err(_) => anyhow::bail!("input state poisoned"),
        };
        let inputs_stopped = snapshot
            .last_contact_message
            .is_none_or(|t| now.duration_since(t) > settings.stale_after);
        if snapshot.new_contacts {
            let plan = compute(
                &mut planner,
                &mut anchors,
                &snapshot,
                now,
                &settings,
                shared,
            );
            publisher.put(plan.clone()).await?;
            last_plan = Some(plan);
            last_publish = Some(now);
            if stale {
                tracing::info!("contact inputs resumed");
                stale = false;
            }
        } else if inputs_stopped && let Some(plan) = &last_plan {
            let mut p = plan.clone();
            p.header = None;
            p.stale = true;
            publisher.put(p).await?;
            last_publish = Some(now);
            if !stale {
                tracing::warn!(
                    "no contact message for {:?}: republishing the last plan as stale",
                    settings.stale_after
                );
                stale = true;
            }
        }
        let mut d = shared.rejects.summary();
        if stale {
            d = format!("contact inputs stopped; last plan republished as stale. {d}");
        }
        if d != detail {
            node.set_state(if stale { "degraded" } else { "running" }, &d);
            detail = d;
        }
    }
}

fn fresh(t: Instant, now: Instant, settings: &Settings) -> bool {
    now.duration_since(t) <= settings.stale_after
}

/// One re-solve from a snapshot of the inputs. Which fingers: those whose latest contact
/// message is fresh and says "in contact". Fewer than 2 → an INVALID_INPUT plan.
pub fn compute(
    planner: &mut GraspPlanner,
    anchors: &mut Anchors,
    inputs: &Inputs,
    now: Instant,
    settings: &Settings,
    shared: &Shared,
) -> pb::GraspPlan {
    let tips = inputs
        .fingertips
        .filter(|(_, t)| fresh(*t, now, settings))
        .map(|(p, _)| p);
    let mut fingers = Vec::with_capacity(4);
    let mut observations: Vec<ContactObservation> = Vec::with_capacity(4);
    let mut fingertip_of: Vec<Option<Vector3<f64>>> = Vec::with_capacity(4);
    let mut finger_index: Vec<usize> = Vec::with_capacity(4);
    let mut notes = Vec::new();
    let exempt = |index: usize| {
        inputs.goal.as_ref().is_some_and(|g| {
            matches!(
                g.roles[index],
                pb::FingerRole::Detached | pb::FingerRole::Idle
            )
        })
    };
    for (index, sample) in inputs.contacts.iter().enumerate() {
        let Some(s) = sample else { continue };
        // A detached finger (the task exempts it: Section VII-D2) is not part of the grasp.
        if !s.in_contact || !fresh(s.received, now, settings) || exempt(index) {
            continue;
        }
        let Some(f) = pb::Finger::named(s.message.finger) else {
            continue;
        };
        let name = finger_chunk(f);
        match wire::contact_observation(&s.message, name, tips.map(|t| t[index])) {
            Ok(o) => {
                fingers.push(Some(f));
                observations.push(o);
                fingertip_of.push(tips.map(|t| t[index]));
                finger_index.push(index);
            }
            Err(e) => {
                shared.rejects.reject("contact frame", &e);
                notes.push(format!(
                    "{name} not used: {e} (no fresh joint state for FK)"
                ));
            }
        }
    }
    let names: Vec<&str> = fingers.iter().flatten().map(|f| finger_chunk(*f)).collect();
    if observations.len() < 2 {
        let mut msg = format!(
            "{} finger(s) in contact ({}); a grasp needs at least 2",
            observations.len(),
            if names.is_empty() {
                "none".to_string()
            } else {
                names.join(", ")
            }
        );
        for n in &notes {
            msg.push_str("; ");
            msg.push_str(n);
        }
        return wire::invalid_plan(msg);
    }
    let object = inputs.object.filter(|o| fresh(o.received, now, settings));
    let com = match &object {
        Some(o) => o.position,
        None => {
            notes.push("COM: contact centroid (no fresh object state)".into());
            observations
                .iter()
                .map(|o| o.position)
                .sum::<Vector3<f64>>()
                / observations.len() as f64
        }
    };
    let velocity = desired_velocity(inputs.goal.as_ref(), object.as_ref(), settings);
    let roles = inputs.goal.map(|g| g.roles);
    let result = planner.plan(&observations, &com, &velocity);
    if let Ok(out) = &result
        && out.outcome.is_force_closure()
    {
        for (tip, &f) in fingertip_of.iter_mut().zip(&finger_index) {
            *tip = tip.map(|t| anchors.anchor(f, t));
        }
        anchors.keep_only(&finger_index);
    }
    let mut plan = match result {
        Ok(out) => wire::plan_message(out, &fingers, &fingertip_of, |i| {
            let role = fingers[i]
                .and_then(pb::Finger::hand)
                .zip(roles)
                .map(|(f, r)| r[f.index()]);
            !matches!(
                role,
                Some(pb::FingerRole::Detached) | Some(pb::FingerRole::Idle)
            )
        }),
        Err(e) => wire::invalid_plan(format!("grasp of {} rejected: {e}", names.join(", "))),
    };
    if plan.status == pb::GraspStatus::ForceClosure as i32 {
        add_detached_fingers(&mut plan, inputs.goal.as_ref(), tips);
    }
    if plan.status == pb::GraspStatus::ForceClosure as i32
        && fingertip_of.iter().any(|t| t.is_none())
    {
        notes.push("x1 at the contact point (no fresh joint state for FK)".into());
    }
    for n in &notes {
        plan.message.push_str("; ");
        plan.message.push_str(n);
    }
    plan
}

/// The task's detached fingers (Section VII-D2: exempt from the coupling, moved to their
/// attractors x⁽²⁾): uncoupled finger plans from the fingertip now to the goal's attractor.
fn add_detached_fingers(
    plan: &mut pb::GraspPlan,
    goal: Option<&GoalSample>,
    tips: Option<[Vector3<f64>; 4]>,
) {
    let (Some(goal), Some(tips)) = (goal, tips) else {
        return;
    };
    for f in handsync_hand::Finger::ALL {
        let i = f.index();
        let Some(target) = goal.detached_targets[i] else {
            continue;
        };
        if goal.roles[i] != pb::FingerRole::Detached {
            continue;
        }
        plan.fingers.push(pb::FingerPlan {
            finger: pb::Finger::from(f) as i32,
            x1: Some(pb::Vec3::from(&tips[i])),
            x2: Some(pb::Vec3::from(&target)),
            lambda: Some(pb::Vec3::default()),
            coupled: false,
        });
    }
}

/// ζ̇_o^d for Eq. 17 from the task goal: a linear DS toward the goal's target pose,
/// v = k (p_target − p), ω = k · rotvec(q_target q⁻¹), each capped, hand-frame axes. Needs a
/// fresh object state; without a goal, a target or an object state → Eq. 16 (hold).
pub fn desired_velocity(
    goal: Option<&GoalSample>,
    object: Option<&ObjectSample>,
    s: &Settings,
) -> DesiredObjectVelocity {
    let (Some(goal), Some(object)) = (goal, object) else {
        return DesiredObjectVelocity::Hold;
    };
    let cap = |v: Vector3<f64>, max: f64| {
        let n = v.norm();
        if n > max { v * (max / n) } else { v }
    };
    let linear = goal
        .target_position
        .map(|t| cap((t - object.position) * s.object_gain, s.max_object_speed))
        .unwrap_or_else(Vector3::zeros);
    let angular = goal
        .target_orientation
        .zip(object.orientation)
        .map(|(t, q)| {
            cap(
                (t * q.inverse()).scaled_axis() * s.object_gain,
                s.max_object_angular_speed,
            )
        })
        .unwrap_or_else(Vector3::zeros);
    if linear == Vector3::zeros() && angular == Vector3::zeros() {
        DesiredObjectVelocity::Hold
    } else {
        DesiredObjectVelocity::Hand { linear, angular }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    #[test]
    fn velocity_points_to_the_target_and_is_capped() {
        let s = Settings::default();
        let object = ObjectSample {
            position: Vector3::zeros(),
            orientation: Some(UnitQuaternion::identity()),
            received: Instant::now(),
        };
        let goal = GoalSample {
            target_position: Some(Vector3::new(0.01, 0.0, 0.0)),
            target_orientation: Some(UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0)),
            roles: [pb::FingerRole::Unspecified; 4],
            detached_targets: [None; 4],
        };
        let DesiredObjectVelocity::Hand { linear, angular } =
            desired_velocity(Some(&goal), Some(&object), &s)
        else {
            panic!("expected a twist");
        };
        assert!((linear - Vector3::new(0.01, 0.0, 0.0)).norm() < 1e-12);
        assert!((angular - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-12);
        assert_eq!(
            desired_velocity(None, Some(&object), &s),
            DesiredObjectVelocity::Hold
        );
        assert_eq!(
            desired_velocity(Some(&goal), None, &s),
            DesiredObjectVelocity::Hold
        );
    }
}
