//! Bus messages ↔ the loop's fixed-size values (done on bus threads, never in the loop).

use handsync_controller::{
    FINGERS, FingerRole, LoopMode, LoopTelemetry, MAX_WAYPOINTS, ObjectSample, PlanInput,
    StateSample,
};
use handsync_proto::v1 as pb;

/// A joint state (already size/finite-checked by the typed subscriber) as a loop sample.
pub fn state_sample(m: &pb::JointState, arrival_ns: u64) -> Option<StateSample> {
    let h = m.header.as_ref()?;
    StateSample::new(&m.position, &m.velocity, h.sequence, h.stamp_ns, arrival_ns).ok()
}

/// The object's palm-frame position (`None` when absent or not finite).
pub fn object_sample(m: &pb::ObjectState) -> Option<ObjectSample> {
    Some(ObjectSample {
        position: m.position.as_ref()?.finite()?,
        valid: true,
    })
}

/// The controller's finger index (ff, mf, rf, th = 0..4) a message names.
fn finger_index(f: i32) -> Option<usize> {
    pb::Finger::hand_of(f).map(|f| f.index())
}

fn v3(v: &Option<pb::Vec3>) -> Option<[f64; 3]> {
    v.as_ref()?.finite()
}

/// A grasp plan (force closure, not stale) as a two-waypoint plan x⁽¹⁾ → x⁽²⁾ with z^d = 0
/// (reach x⁽²⁾); `coupled = false` → independent; fingers absent from the plan (not in
/// contact when it was solved) approach the object again, uncoupled
/// ([`PlanInput::keep_absent`]).
pub fn grasp_plan(m: &pb::GraspPlan, generation: u64) -> Result<PlanInput, String> {
    if m.status != pb::GraspStatus::ForceClosure as i32 {
        return Err(format!(
            "grasp plan status {} is not FORCE_CLOSURE",
            m.status
        ));
    }
    if m.stale {
        return Err("grasp plan marked stale".into());
    }
    let mut w = [[[0.0; 3]; FINGERS]; 2];
    let mut roles = [FingerRole::Inactive; FINGERS];
    for f in &m.fingers {
        let i = finger_index(f.finger).ok_or("finger unspecified")?;
        w[0][i] = v3(&f.x1).ok_or("finger plan without a finite x1")?;
        w[1][i] = v3(&f.x2).ok_or("finger plan without a finite x2")?;
        roles[i] = if f.coupled {
            FingerRole::Coupled
        } else {
            FingerRole::Independent
        };
    }
    if roles.iter().all(|r| *r == FingerRole::Inactive) {
        return Err("grasp plan has no fingers".into());
    }
    PlanInput::new(generation, &w, roles, 0.0)
        .map(PlanInput::keeping_absent_fingers)
        .map_err(|e| e.to_string())
}

/// A task goal as a chained sequence: waypoints x1[0], x2[0], x2[1], … per finger (segment m
/// runs x⁽ᵐ⁾ → x⁽ᵐ⁺¹⁾; x1[m > 0] is taken to equal x2[m − 1]). Every listed finger needs the
/// same number of steps; fingers not listed are inactive.
pub fn task_goal(m: &pb::TaskGoal, generation: u64) -> Result<PlanInput, String> {
    let mut w = [[[0.0; 3]; FINGERS]; MAX_WAYPOINTS];
    let mut roles = [FingerRole::Inactive; FINGERS];
    let mut steps = None;
    for f in &m.fingers {
        let i = finger_index(f.finger).ok_or("finger unspecified")?;
        let n = f.x2.len();
        if n == 0 || f.x1.is_empty() {
            return Err("finger attractors need x1 and x2".into());
        }
        if n + 1 > MAX_WAYPOINTS {
            return Err(format!(
                "{n} steps: at most {} supported",
                MAX_WAYPOINTS - 1
            ));
        }
        if *steps.get_or_insert(n) != n {
            return Err("fingers have different numbers of steps".into());
        }
        w[0][i] = f.x1[0].finite().ok_or("x1 not finite")?;
        for (k, x) in f.x2.iter().enumerate() {
            w[k + 1][i] = x.finite().ok_or("x2 not finite")?;
        }
        roles[i] = match pb::FingerRole::try_from(f.role).unwrap_or(pb::FingerRole::Contributing) {
            pb::FingerRole::Detached => FingerRole::Independent,
            pb::FingerRole::Idle => FingerRole::Inactive,
            _ => FingerRole::Coupled,
        };
    }
    let steps = steps.ok_or("task goal has no fingers")?;
    // Inactive fingers hold still: copy their (zero) first waypoint through the sequence.
    for i in 0..FINGERS {
        if roles[i] == FingerRole::Inactive {
            for k in 1..=steps {
                w[k][i] = w[0][i];
            }
        }
    }
    PlanInput::new(generation, &w[..steps + 1], roles, m.z_desired).map_err(|e| e.to_string())
}

/// The proto control mode of a loop mode.
pub fn control_mode(mode: LoopMode) -> pb::ControlMode {
    match mode {
        LoopMode::Idle => pb::ControlMode::Idle,
        LoopMode::Active => pb::ControlMode::Active,
        LoopMode::SafeStop => pb::ControlMode::SafeStop,
    }
}

fn vec3(v: [f64; 3]) -> Option<pb::Vec3> {
    Some(v.into())
}

/// The telemetry message of a loop telemetry snapshot.
pub fn telemetry(
    t: &LoopTelemetry,
    controller: &str,
    adaptation: &str,
    kappa_star: &[f64],
) -> pb::ControllerTelemetry {
    let h = &t.hand;
    pb::ControllerTelemetry {
        header: None,
        z_coupling: h.z_coupling,
        z_desired: t.z_desired,
        fingers: (0..FINGERS)
            .map(|i| pb::FingerTelemetry {
                finger: pb::Finger::from(handsync_hand::Finger::ALL[i]) as i32,
                alpha: h.alpha[i],
                z: h.z[i],
                position: vec3(h.x[i]),
                desired_velocity: vec3(h.x_dot_desired[i]),
                tracking_error: h.task_error[i],
                stiffness: h.stiffness[i].to_vec(),
                torque: t.torque[i * 4..i * 4 + 4].to_vec(),
                coupled: t.roles[i] == FingerRole::Coupled,
                box_projections: h.box_projections[i],
                windup_freezes: h.windup_freezes[i],
            })
            .collect(),
        loop_time_us: t.loop_time_ns as f64 * 1e-3,
        period_jitter_us: t.period_jitter_ns as f64 * 1e-3,
        deadline_misses: t.deadline_misses,
        cycles: t.cycles,
        mode: control_mode(t.mode) as i32,
        controller: controller.to_string(),
        adaptation: adaptation.to_string(),
        kappa_star: kappa_star.to_vec(),
        state_stamp_ns: t.state_stamp_ns,
    }
}
