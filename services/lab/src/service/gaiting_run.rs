//! `handsync lab finger-gaiting`, execution stage: the learned plan run on the simulated hand
//! (Table III). Each replicate starts the sim (cuboid, lockstep), the grasp service with
//! contact frames from the cuboid's shape, its pose and the hand's FK (`--shape-contacts`,
//! as the paper did here: Section VII-D3) and the adaptive controller; after the hand-over it
//! runs [`PlanExecutor`] on every object pose and publishes its goals, and judges each rolling
//! task: the object turned by at least half the plan's roll and was still held.

use std::path::Path;
use std::time::{Duration, Instant};

use handsync_bus::{Node, Qos};
use handsync_hand::HandModel;
use handsync_proto::v1 as pb;
use handsync_segmenter::TaskPlan;
use nalgebra::{Isometry3, SVector};

use super::binaries::Binaries;
use super::error::RunError;
use super::gaiting::wait_alive;
use super::observe::{Observer, sim_seconds};
use super::stack::{controller_args, spawn, start_recorder, stop_children};
use crate::gaiting::{
    Disturb, ExecutionSettings, GoalCommand, Observation, Perturbation, PerturbationSchedule,
    PlanExecutor, SegmentLog, roll_about,
};
use crate::{Controller, LabError, Protocol};

/// The hand-over: the sim releases the cuboid this long after the controller's first ACTIVE
/// command (once every fingertip touches it, within the grip wait), and the executor starts
/// `SETTLE_S` after that.
const RELEASE_AFTER_S: f64 = 3.0;
const GRIP_WAIT_S: f64 = 5.0;
const SETTLE_S: f64 = 2.0;
/// Held: the object stays within this of where it was when the execution started (m) and
/// at least two fingertips touch it.
const DROP_DISTANCE_M: f64 = 0.03;
/// A task succeeds when the object turned by at least this fraction of the plan's roll.
pub const ROLL_SUCCESS_FRACTION: f64 = 0.5;

/// One replicate's outcome.
#[derive(Debug, Clone)]
pub struct GaitingTrial {
    /// 0-based replicate.
    pub replicate: u32,
    /// Roll of each rolling task (rad), as far as the trial got.
    pub task_rolls: Vec<f64>,
    /// The plan's roll per task (rad).
    pub planned_roll: f64,
    /// Per task: turned enough and held.
    pub task_success: Vec<bool>,
    /// The object was dropped (not held).
    pub dropped: bool,
    /// Why the trial stopped early, if it did.
    pub aborted: Option<String>,
    /// The executor's log of the task segments it ran.
    pub segments: Vec<SegmentLog>,
    /// (t, roll about the plan's axis since the start of the execution (rad), fingers in
    /// contact), every 4th object pose.
    pub series: Vec<(f64, f64, u8)>,
    /// (t, contributing per finger, model order) each time a goal changed the roles.
    pub roles: Vec<(f64, [bool; 4])>,
    /// Fingers (model order) the executor moved for the object's stance, in order.
    pub stance_moves: Vec<usize>,
    /// Wall-clock seconds of the trial, start-up to stop.
    pub wall_s: f64,
}

/// The wire's name of model-order finger `i`.
fn wire_finger(i: usize) -> pb::Finger {
    pb::Finger::from(handsync_hand::Finger::ALL[i])
}

/// The executor's goal as a TaskGoal: every finger with its role; attractor pairs while
/// re-positioning (the controller runs them), the target orientation while rolling (the
/// grasp service turns it into Eq. 17 attractors).
pub fn task_goal(g: &GoalCommand) -> pb::TaskGoal {
    let fingers = (0..4)
        .map(|i| pb::FingerAttractors {
            finger: wire_finger(i) as i32,
            role: if g.contributing[i] {
                pb::FingerRole::Contributing
            } else {
                pb::FingerRole::Detached
            } as i32,
            x1: g
                .attractors
                .map_or(vec![], |a| vec![pb::Vec3::from(&a[i].0)]),
            x2: g
                .attractors
                .map_or(vec![], |a| vec![pb::Vec3::from(&a[i].1)]),
        })
        .collect();
    pb::TaskGoal {
        header: None,
        z_desired: 0.0,
        object_target_position: None,
        object_target_orientation: g.target_orientation.map(|q| pb::Quat {
            w: q.w,
            x: q.i,
            y: q.j,
            z: q.k,
        }),
        fingers,
        name: g.name.clone(),
        start_stamp_ns: 0,
    }
}

/// A perturbation's disturbance as the sim's message (forces in the palm frame).
pub fn disturbance(d: &Disturb) -> pb::Disturbance {
    let base = pb::Disturbance {
        frame: "palm".into(),
        ..Default::default()
    };
    match *d {
        Disturb::PullFinger {
            finger,
            force,
            duration_s,
        } => pb::Disturbance {
            kind: pb::DisturbanceKind::PullFinger as i32,
            finger: wire_finger(finger) as i32,
            vector: Some(pb::Vec3::from(&force)),
            duration_s,
            ..base
        },
        Disturb::PushObject { force, duration_s } => pb::Disturbance {
            kind: pb::DisturbanceKind::PushObject as i32,
            vector: Some(pb::Vec3::from(&force)),
            duration_s,
            ..base
        },
        Disturb::HangPendulum { mass_fraction } => pb::Disturbance {
            kind: pb::DisturbanceKind::HangPendulum as i32,
            mass_fraction,
            ..base
        },
    }
}

/// Runs replicate `replicate` of the plan on `node`'s bus, with `perturbation`.
#[allow(clippy::too_many_arguments)] // the run's shared parts and this replicate's
pub async fn run_replicate(
    node: &Node,
    rendezvous: &str,
    bins: &Binaries,
    plan: &TaskPlan,
    settings: ExecutionSettings,
    perturbation: Perturbation,
    replicate: u32,
    seed: u64,
    logs: &Path,
    record: Option<&Path>,
) -> Result<GaitingTrial, RunError> {
    let started = Instant::now();
    let keys = node.keys().clone();
    let hand = HandModel::allegro_left();
    let settings = ExecutionSettings {
        tip_radius_m: hand.fingertip_capsule(handsync_hand::Finger::Index).radius,
        ..settings
    };
    let mut executor = PlanExecutor::new(plan.clone(), settings)?;
    let (planned_roll, axis) = executor.planned_roll();
    let goal_pub = node
        .publisher::<pb::TaskGoal>(&keys.task_goal(), Qos::Reliable)
        .await?;
    let disturbance_pub = node
        .publisher::<pb::Disturbance>(&keys.sim_disturbance(), Qos::Reliable)
        .await?;
    let mut schedule = PerturbationSchedule::new(perturbation);
    let (_o, mut objects) = node
        .subscribe_channel::<pb::ObjectState>(&keys.object_state(), 65536)
        .await?;
    let (_j, mut joints) = node
        .subscribe_channel::<pb::JointState>(&keys.joints_state(), 65536)
        .await?;
    let (_c, mut contacts) = node
        .subscribe_channel::<pb::ContactFrame>(&keys.debug_contact_all(), 65536)
        .await?;
    let (_t, mut telemetry) = node
        .subscribe_channel::<pb::ControllerTelemetry>(&keys.controller_telemetry(), 4096)
        .await?;
    let stem = perturbation.file_stem();
    let log = |s: &str| logs.join(format!("{stem}-{replicate}-{s}.log"));
    let mut recorder = Vec::new();
    if let (Some(out), Some(bin)) = (record, &bins.handsync) {
        if let Some(dir) = out.parent() {
            std::fs::create_dir_all(dir).map_err(LabError::io(dir))?;
        }
        recorder.push(("recorder", start_recorder(bin, rendezvous, out)?));
    }
    let sim_args: Vec<String> = vec![
        "--scene".into(),
        "cuboid".into(),
        "--stepping".into(),
        "lockstep".into(),
        "--lockstep-timeout-ms".into(),
        "1000".into(),
        "--seed".into(),
        seed.to_string(),
        "--release-after".into(),
        RELEASE_AFTER_S.to_string(),
        "--grip-wait".into(),
        GRIP_WAIT_S.to_string(),
        "--duration".into(),
        (RELEASE_AFTER_S + GRIP_WAIT_S + SETTLE_S + 30.0 * settings.tasks as f64).to_string(),
    ];
    // Eq. 17's δ and the object DS's gain as in the in-hand experiments (Table II): with the
    // service's default δ (one tactile period) the attractors lead the contacts by a fraction
    // of a millimetre and the cuboid does not turn. Re-solves on the sim clock, as in the
    // other experiments.
    let protocol = Protocol::full();
    let grasp_args: Vec<String> = vec![
        "--clock".into(),
        "sim".into(),
        "--shape-contacts".into(),
        "cuboid".into(),
        "--object-gain".into(),
        protocol.object_gain.to_string(),
        "--delta".into(),
        protocol.delta_s.to_string(),
    ];
    let mut children = vec![
        (
            "grasp",
            spawn(&bins.grasp, rendezvous, &grasp_args, &log("grasp"), None)?,
        ),
        (
            "sim",
            spawn(&bins.sim, rendezvous, &sim_args, &log("sim"), None)?,
        ),
    ];
    for name in ["grasp", "sim"] {
        let i = children.iter().position(|(n, _)| *n == name).unwrap_or(0);
        if let Err(e) = wait_alive(node, &mut children[i].1, name, Duration::from_secs(60)).await {
            stop_children(&mut children, Duration::from_secs(3)).await;
            stop_children(&mut recorder, Duration::from_secs(5)).await;
            return Err(e);
        }
    }
    let ctrl_args = controller_args(Controller::Adaptive, false);
    children.push((
        "controller",
        spawn(
            &bins.controller,
            rendezvous,
            &ctrl_args,
            &log("controller"),
            None,
        )?,
    ));

    let mut observer = Observer::default();
    let mut contact: [Option<(bool, f64)>; 4] = [None; 4];
    let mut joints_q: Option<SVector<f64, 16>> = None;
    let mut active_at: Option<f64> = None;
    let mut latest_t = 0.0;
    let mut exec_start: Option<Isometry3<f64>> = None;
    let mut series = Vec::new();
    let mut roles: Vec<(f64, [bool; 4])> = Vec::new();
    let mut n = 0usize;
    let mut dropped = false;
    let mut loose_since: Option<f64> = None;
    let limit = Duration::from_secs_f64(120.0 + 60.0 * settings.tasks as f64);
    let mut tick = tokio::time::interval(Duration::from_millis(250));
    let aborted: Option<String> = loop {
        tokio::select! {
            m = objects.recv() => {
                let Some((_, m)) = m else { break Some("object channel closed".into()) };
                let Some(s) = observer.object(&m) else { continue };
                let pose = s.pose();
                latest_t = s.t;
                let in_contact = contact.map(|c| c.is_some_and(|(on, at)| on && (s.t - at).abs() < 0.1));
                let touching = in_contact.iter().filter(|c| **c).count() as u8;
                let Some(active) = active_at else { continue };
                let ready = s.t >= active + RELEASE_AFTER_S + SETTLE_S && touching == 4
                    || s.t >= active + RELEASE_AFTER_S + GRIP_WAIT_S + SETTLE_S;
                if exec_start.is_none() {
                    if !ready { continue; }
                    exec_start = Some(pose);
                }
                let start = exec_start.unwrap_or(pose);
                n += 1;
                if n.is_multiple_of(4) || n == 1 {
                    let roll = roll_about(&start, &pose, &axis);
                    series.push((s.t, roll, touching));
                }
                if (pose.translation.vector - start.translation.vector).norm() > DROP_DISTANCE_M {
                    dropped = true;
                    series.push((s.t, f64::NAN, touching));
                    break None;
                }
                if touching < 2 {
                    let since = *loose_since.get_or_insert(s.t);
                    if s.t - since > 0.5 {
                        dropped = true;
                        break None;
                    }
                } else {
                    loose_since = None;
                }
                let Some(q) = joints_q else { continue };
                let fingertips = handsync_hand::Finger::ALL
                    .map(|f| hand.fingertip_position(f, &HandModel::finger_joints(&q, f)));
                let obs = Observation { t: s.t, object: pose, fingertips, in_contact };
                if let Some(goal) = executor.step(&obs) {
                    if roles.last().is_none_or(|(_, r)| *r != goal.contributing) {
                        roles.push((obs.t, goal.contributing));
                    }
                    goal_pub.put(task_goal(&goal)).await?;
                }
                for d in schedule.step(&obs, executor.rolling_segment()) {
                    disturbance_pub.put(disturbance(&d)).await?;
                }
                if executor.finished() {
                    break None;
                }
            }
            m = joints.recv() => {
                if let Some((_, m)) = m
                    && let Ok(q) = <[f64; 16]>::try_from(m.position.as_slice()) {
                    joints_q = Some(SVector::<f64, 16>::from(q));
                }
            }
            m = contacts.recv() => {
                if let Some((_, c)) = m
                    && let (Some(t), Some(f)) = (sim_seconds(&c.header), pb::Finger::hand_of(c.finger)) {
                    contact[f.index()] = Some((c.status == pb::ContactStatus::InContact as i32, t));
                }
            }
            m = telemetry.recv() => {
                if let Some((_, t)) = m
                    && t.mode == pb::ControlMode::Active as i32
                    && active_at.is_none() {
                    // Telemetry is stamped with the controller's clock: the sim time is the
                    // latest object pose's.
                    active_at = Some(latest_t);
                }
            }
            _ = tick.tick() => {
                if let Some((dead, _)) = children.iter_mut().find_map(|(n, c)| c.try_wait().ok().flatten().map(|s| (*n, s))) {
                    break Some(format!("{dead} exited"));
                }
                if started.elapsed() > limit {
                    break Some(format!("no end after {:.0} s of wall time", limit.as_secs_f64()));
                }
            }
        }
    };
    stop_children(&mut children, Duration::from_secs(3)).await;
    stop_children(&mut recorder, Duration::from_secs(5)).await;
    let task_rolls = executor.task_rolls.clone();
    let task_success = task_rolls
        .iter()
        .map(|r| *r >= ROLL_SUCCESS_FRACTION * planned_roll)
        .collect();
    if exec_start.is_none() && aborted.is_none() {
        return Err(LabError::Invalid(format!(
            "replicate {replicate}: the hand-over never completed"
        ))
        .into());
    }
    Ok(GaitingTrial {
        replicate,
        task_rolls,
        planned_roll,
        task_success,
        dropped,
        aborted,
        segments: executor.log.clone(),
        series,
        roles,
        stance_moves: executor.stance_moves.clone(),
        wall_s: started.elapsed().as_secs_f64(),
    })
}
