//! One trial: start the stack, follow the schedule, send the experiment's command at the
//! reference, judge, stop everything.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use handsync_bus::{Node, Qos};
use handsync_proto::v1 as pb;

use super::binaries::Binaries;
use super::error::RunError;
use super::observe::Observer;
use super::stack::{Stack, Stepping, start_recorder, stop_children};
use crate::criteria::{GraspCriteria, GraspJudge, Verdict, distance};
use crate::protocol::{Controller, Experiment, InHandTask, LabObject, Protocol};
use crate::schedule::{Schedule, Step};
use crate::tracking;
use crate::trial::{PoseSample, TrialResult};
use crate::variation::Variation;

/// Keep every n-th object sample (250 Hz) in the series: 62.5 Hz.
const SERIES_EVERY: usize = 4;

/// What one trial runs.
#[derive(Debug, Clone)]
pub struct TrialSpec {
    /// The experiment.
    pub experiment: Experiment,
    /// The object.
    pub object: LabObject,
    /// The in-hand task (`None` for the wrist rotation).
    pub task: Option<InHandTask>,
    /// The low-level controller.
    pub controller: Controller,
    /// 1-based attempt of this object (and task) with this controller.
    pub attempt: u32,
    /// How this replicate varies.
    pub variation: Variation,
    /// The schedule of a trial (simulated seconds).
    pub protocol: Protocol,
    /// How the sim advances.
    pub stepping: Stepping,
    /// MCAP file of the trial (`--record`).
    pub record: Option<PathBuf>,
    /// The adaptive controller's initial gains (a gains file; `None`: zero gains).
    pub initial_gains: Option<PathBuf>,
    /// `--warm-start`: where this trial's final gains are kept for the next trial of its cell
    /// (Algorithm 1: "once a task is completed, store the trained gains and use them as the
    /// initial guess for new trials"); not when the trial was aborted.
    pub keep_gains: Option<PathBuf>,
}

impl TrialSpec {
    /// `cuboid-rotate-30deg-adaptive-3`.
    pub fn slug(&self) -> String {
        let task = self
            .task
            .map_or(String::new(), |t| format!("-{}", t.name()));
        format!(
            "{}{task}-{}-{}",
            self.object.scene(),
            self.controller.name(),
            self.attempt
        )
    }

    fn schedule(&self) -> Schedule {
        Schedule::new(self.protocol, self.experiment, self.variation.release_after)
    }

    /// The sim's flags for this replicate.
    pub fn sim_args(&self) -> Vec<String> {
        let v = &self.variation;
        let mut a: Vec<String> = vec![
            "--scene".into(),
            self.object.scene().into(),
            "--stepping".into(),
            self.stepping.name().into(),
            "--seed".into(),
            v.sim_seed.to_string(),
            "--release-after".into(),
            format!("{:.4}", v.release_after),
            "--grip-wait".into(),
            self.protocol.grip_wait.to_string(),
            "--mass-scale".into(),
            format!("{:.5}", v.mass_scale),
            // The sim stops by itself a while after the latest possible end.
            "--duration".into(),
            format!("{:.1}", self.schedule().latest_end() + 30.0),
        ];
        if self.stepping == Stepping::Lockstep {
            // Strict lockstep on a loaded machine: wait for the answering command.
            a.extend(["--lockstep-timeout-ms".into(), "1000".into()]);
        }
        a.push("--object-offset".into());
        a.extend(v.position_offset.iter().map(|x| format!("{x:.6}")));
        a.push("--object-rotation".into());
        a.extend(v.rotation_deg.iter().map(|x| format!("{x:.4}")));
        a
    }

    /// The result of this trial before anything was measured.
    pub fn unmeasured(&self, verdict: Verdict) -> TrialResult {
        TrialResult::unmeasured(
            self.experiment,
            (self.object, self.task, self.controller),
            self.attempt,
            self.variation,
            verdict,
        )
    }

    fn criteria(&self) -> GraspCriteria {
        match self.experiment {
            Experiment::WristRotation => GraspCriteria::wrist_rotation(),
            Experiment::InHand => GraspCriteria::in_hand(),
        }
    }
}

/// The gains file the controller of a trial loads and, with `--save-gains`, writes on stop
/// (`HANDSYNC_MODELS_DIR/controller/gains-left.json`; the lab runs the left hand).
const GAINS_FILE: &str = "gains-left.json";

/// Copies the gains a successful trial saved into the cell's file: temp + rename, so an
/// interrupted copy never leaves half a file for the next trial.
fn keep_gains(saved: &Path, cell: &Path) -> Result<(), RunError> {
    let io = |source| RunError::Io {
        path: cell.to_path_buf(),
        source,
    };
    if let Some(dir) = cell.parent() {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let tmp = cell.with_extension("json.tmp");
    std::fs::copy(saved, &tmp).map_err(io)?;
    std::fs::rename(&tmp, cell).map_err(io)
}

/// What is published during a trial on the runner's node.
pub struct Outputs {
    pub wrist: handsync_bus::TypedPublisher<pb::WristProfile>,
    pub goal: handsync_bus::TypedPublisher<pb::TaskGoal>,
}

impl Outputs {
    pub async fn declare(node: &Node) -> Result<Outputs, RunError> {
        let k = node.keys();
        Ok(Outputs {
            wrist: node.publisher(&k.sim_wrist(), Qos::Reliable).await?,
            goal: node.publisher(&k.task_goal(), Qos::Reliable).await?,
        })
    }
}

/// The command of the experiment, sent at the reference.
async fn command(out: &Outputs, spec: &TrialSpec, reference: &PoseSample) -> Result<(), RunError> {
    match spec.task {
        None => {
            out.wrist
                .put(pb::WristProfile {
                    header: None,
                    target_angle: spec.protocol.wrist_target,
                    duration_s: spec.protocol.rotation_s,
                })
                .await?;
        }
        Some(task) => {
            let (p, q) = tracking::target_pose(
                task.motion(&spec.protocol),
                reference.position,
                reference.orientation,
            );
            out.goal
                .put(pb::TaskGoal {
                    header: None,
                    z_desired: 0.0,
                    object_target_position: Some(p.into()),
                    object_target_orientation: Some(pb::Quat {
                        w: q[0],
                        x: q[1],
                        y: q[2],
                        z: q[3],
                    }),
                    fingers: vec![],
                    name: task.name().into(),
                    start_stamp_ns: 0,
                })
                .await?;
        }
    }
    Ok(())
}

/// Runs one trial on `node`'s bus (rendezvous `rendezvous`). `phase` is told each phase.
#[allow(clippy::too_many_arguments)] // the run's shared parts and this trial's
pub async fn run_trial(
    node: &Node,
    outputs: &Outputs,
    rendezvous: &str,
    bins: &Binaries,
    spec: &TrialSpec,
    logs: &Path,
    interrupted: &std::sync::atomic::AtomicBool,
    mut phase: impl FnMut(&'static str),
) -> Result<TrialResult, RunError> {
    let started = Instant::now();
    let keys = node.keys().clone();
    let dropped_before = node.stats().total_dropped();
    let (_o, mut objects) = node
        .subscribe_channel::<pb::ObjectState>(&keys.object_state(), 65536)
        .await?;
    let (_c, mut contacts) = node
        .subscribe_channel::<pb::ContactFrame>(&keys.debug_contact_all(), 65536)
        .await?;
    let (_t, mut telemetry) = node
        .subscribe_channel::<pb::ControllerTelemetry>(&keys.controller_telemetry(), 65536)
        .await?;
    let (_g, mut plans) = node
        .subscribe_channel::<pb::GraspPlan>(&keys.grasp_plan(), 65536)
        .await?;
    let mut recorder: Vec<(&'static str, tokio::process::Child)> =
        match (&spec.record, &bins.handsync) {
            (Some(out), Some(bin)) => vec![("recorder", start_recorder(bin, rendezvous, out)?)],
            _ => vec![],
        };
    let models = std::env::temp_dir().join(format!(
        "handsync-lab-{}-{}",
        std::process::id(),
        spec.slug()
    ));
    let _ = std::fs::create_dir_all(&models);
    let trial_gains = models.join("controller").join(GAINS_FILE);
    if let Some(initial) = &spec.initial_gains {
        let _ = std::fs::create_dir_all(models.join("controller"));
        std::fs::copy(initial, &trial_gains).map_err(|source| RunError::Io {
            path: initial.to_path_buf(),
            source,
        })?;
    }
    phase("start");
    let stack = Stack::start(node.session(), &keys, bins, rendezvous, spec, logs, &models).await;
    let mut stack = match stack {
        Ok(s) => s,
        Err(e) => {
            stop_children(&mut recorder, Duration::from_secs(5)).await;
            return Err(e);
        }
    };

    let mut schedule = spec.schedule();
    let mut observer = Observer::default();
    let mut judge = GraspJudge::new(spec.criteria());
    let mut reference: Option<PoseSample> = None;
    let mut motion: Vec<PoseSample> = Vec::new();
    let mut force_closure = 0u64;
    let mut latest_t = 0.0;
    let mut n_obj = 0usize;
    let mut shown = schedule.phase();
    // Wall-clock bound: generous for a loaded 2-core machine.
    let limit = Duration::from_secs_f64(60.0 + 20.0 * schedule.latest_end());
    let mut tick = tokio::time::interval(Duration::from_millis(250));
    let verdict: Verdict = loop {
        tokio::select! {
            m = objects.recv() => {
                let Some((_, m)) = m else { break Verdict::Aborted { why: "object channel closed".into() } };
                let Some(mut s) = observer.object(&m) else { continue };
                latest_t = s.t;
                let rel = schedule.since_reference(s.t);
                let step = schedule.on_sample(s.t, s.contacts == 4);
                if schedule.phase() != shown {
                    shown = schedule.phase();
                    phase(shown.name(spec.experiment));
                }
                if step == Step::Reference {
                    s.t = 0.0;
                    reference = Some(s);
                    judge.feed(s);
                    motion.push(s);
                    command(outputs, spec, &s).await?;
                } else if let Some(rel) = rel {
                    s.t = rel;
                    judge.feed(s);
                    n_obj += 1;
                    if n_obj.is_multiple_of(SERIES_EVERY) || step == Step::Finish {
                        motion.push(s);
                    }
                    if step == Step::Finish {
                        break judge.verdict();
                    }
                    if let Some(v) = judge.lost() {
                        break v.clone();
                    }
                }
            }
            m = contacts.recv() => {
                if let Some((_, c)) = m { observer.contact(&c); }
            }
            m = telemetry.recv() => {
                if let Some((_, t)) = m
                    && t.mode == pb::ControlMode::Active as i32 {
                    schedule.on_active(latest_t);
                }
            }
            m = plans.recv() => {
                if let Some((_, p)) = m
                    && p.status == pb::GraspStatus::ForceClosure as i32 && !p.stale {
                    force_closure += 1;
                }
            }
            _ = tick.tick() => {
                if interrupted.load(std::sync::atomic::Ordering::Relaxed) {
                    break Verdict::Aborted { why: "interrupted".into() };
                }
                if let Some(dead) = stack.exited() {
                    break Verdict::Aborted { why: format!("{dead} exited") };
                }
                if started.elapsed() > limit {
                    break Verdict::Aborted { why: format!("no end after {:.0} s of wall time (simulated t = {latest_t:.2} s)", limit.as_secs_f64()) };
                }
            }
        }
    };
    phase("judged");
    stack.stop(Duration::from_secs(3)).await;
    stop_children(&mut recorder, Duration::from_secs(5)).await;
    if let Some(cell) = &spec.keep_gains
        && !matches!(verdict, Verdict::Aborted { .. })
        && trial_gains.exists()
    {
        keep_gains(&trial_gains, cell)?;
    }
    let _ = std::fs::remove_dir_all(&models);

    let displacement: Vec<(f64, f64)> = match &reference {
        Some(r) => motion
            .iter()
            .map(|s| (s.t, distance(&s.position, &r.position)))
            .collect(),
        None => vec![],
    };
    let (tracking_error_pct, error_profile) = match (spec.task, &reference) {
        (Some(task), Some(r)) => {
            let m = task.motion(&spec.protocol);
            let from = spec.protocol.manipulate_s - spec.protocol.steady_window_s;
            (
                tracking::steady_state_error_pct(m, r, &motion, from),
                motion
                    .iter()
                    .map(|s| (s.t, tracking::error_pct(m, r, s)))
                    .collect(),
            )
        }
        _ => (f64::NAN, vec![]),
    };
    Ok(TrialResult {
        max_displacement: judge.max_displacement(),
        final_displacement: judge.displacement(),
        tracking_error_pct,
        force_closure_plans: force_closure,
        dropped_messages: node.stats().total_dropped().saturating_sub(dropped_before)
            + observer.refused
            + judge.rejected(),
        wall_s: started.elapsed().as_secs_f64(),
        displacement,
        error_profile,
        ..spec.unmeasured(verdict)
    })
}
