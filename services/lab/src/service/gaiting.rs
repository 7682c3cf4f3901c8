//! `handsync lab finger-gaiting`, learning stage (Section VII-D, Appendix D): the sim's
//! teacher demonstrates the rolling of the cuboid (`handsync-sim --teacher rolling`, one
//! process per demonstration, each with its own seed), the runner records each from the bus
//! into the segmenter's demonstration format, and the segmenter service learns the task
//! segments, finger roles and attractors from them (`handsync-segmenter submit` against a
//! `handsync-segmenter serve` on the same bus). The teacher's phases reach the result only as
//! the labels the Hamming error is measured against.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use handsync_hand::HandModel;
use handsync_proto::v1 as pb;
use handsync_segmenter::JobOutcome;

use super::binaries::Binaries;
use super::error::RunError;
use super::observe::{Observer, sim_seconds};
use super::stack::{spawn, stop_children, wait_for_tokens};
use crate::LabError;
use crate::gaiting::{AssemblyStats, DemoRecording};

/// What `handsync lab finger-gaiting` learns from.
#[derive(Debug, Clone)]
pub struct GaitingOptions {
    /// Demonstrations (each one sim process, seed `seed + i`).
    pub demos: u32,
    /// Rolling tasks per demonstration.
    pub rolling_tasks: usize,
    /// Seed of the first demonstration.
    pub seed: u64,
    /// Segmenter trials and Gibbs sweeps per trial (the paper: 100 × 2,000).
    pub trials: u32,
    /// Gibbs sweeps per segmenter trial.
    pub iterations: u32,
    /// Output folder (demonstrations, outcome, plan).
    pub out: PathBuf,
    /// The hand's name on the bus.
    pub hand: String,
    /// The rendezvous the runner listens on (None: a free loopback port).
    pub listen: Option<String>,
    /// An MCAP recording of every execution replicate (`OUT/mcap/gaiting-<r>.mcap`).
    pub record: bool,
}

/// What the learning stage produced.
#[derive(Debug)]
pub struct LearnedPlan {
    /// Each demonstration (its name) and how its recording assembled.
    pub demonstrations: Vec<(String, AssemblyStats)>,
    /// The segmenter's outcome: task segments, finger roles and attractors.
    pub outcome: JobOutcome,
    /// The persisted outcome (with the library plan) and the wire plan.
    pub outcome_path: PathBuf,
    /// The wire plan (`plan.pb`).
    pub plan_path: PathBuf,
    /// Wall-clock seconds of the demonstrations.
    pub demo_wall_s: f64,
    /// Wall-clock seconds of the segmentation.
    pub segment_wall_s: f64,
}

/// Subscriptions that fill one shared recording.
struct Recorder {
    recording: Arc<Mutex<DemoRecording>>,
    _subs: Vec<handsync_bus::TypedSubscriber>,
}

impl Recorder {
    async fn declare(node: &handsync_bus::Node) -> Result<Recorder, RunError> {
        let recording = Arc::new(Mutex::new(DemoRecording::default()));
        let keys = node.keys().clone();
        let mut subs = Vec::new();
        let r = recording.clone();
        let observer = Arc::new(Mutex::new(Observer::default()));
        subs.push(
            node.subscribe::<pb::ObjectState, _>(&keys.object_state(), move |m, _| {
                let sample = observer.lock().ok().and_then(|mut o| o.object(&m));
                if let (Some(s), Ok(mut r)) = (sample, r.lock()) {
                    r.object.push((s.t, s.position, s.orientation));
                }
            })
            .await?,
        );
        let r = recording.clone();
        subs.push(
            node.subscribe::<pb::JointState, _>(&keys.joints_state(), move |m, _| {
                let (Some(t), Ok(q)) = (sim_seconds(&m.header), <[f64; 16]>::try_from(m.position))
                else {
                    return;
                };
                if let Ok(mut r) = r.lock() {
                    r.joints.push((t, q));
                }
            })
            .await?,
        );
        let r = recording.clone();
        subs.push(
            node.subscribe::<pb::ContactFrame, _>(&keys.debug_contact_all(), move |m, _| {
                let (Some(t), Some(f)) = (sim_seconds(&m.header), pb::Finger::hand_of(m.finger))
                else {
                    return;
                };
                let on = m.status == pb::ContactStatus::InContact as i32;
                if let Ok(mut r) = r.lock() {
                    r.contacts.push((t, f, if on { m.force } else { 0.0 }));
                }
            })
            .await?,
        );
        let r = recording.clone();
        subs.push(
            node.subscribe::<pb::TeacherPhase, _>(&keys.debug_teacher(), move |m, _| {
                let Some(t) = sim_seconds(&m.header) else {
                    return;
                };
                if let Ok(mut r) = r.lock() {
                    r.phases.push((t, m.phase));
                }
            })
            .await?,
        );
        Ok(Recorder {
            recording,
            _subs: subs,
        })
    }

    fn take(&self) -> DemoRecording {
        self.recording
            .lock()
            .map(|mut r| std::mem::take(&mut *r))
            .unwrap_or_default()
    }
}

/// Runs one demonstration: the sim in teacher mode until its script ends.
async fn demonstrate(
    bins: &Binaries,
    rendezvous: &str,
    recorder: &Recorder,
    opts: &GaitingOptions,
    i: u32,
    logs: &Path,
) -> Result<DemoRecording, RunError> {
    let seed = opts.seed + u64::from(i);
    let args: Vec<String> = [
        "--scene",
        "cuboid",
        "--stepping",
        "realtime",
        "--teacher",
        "rolling",
        "--teacher-tasks",
        &opts.rolling_tasks.to_string(),
        "--seed",
        &seed.to_string(),
        "--contact-rate-hz",
        "50",
    ]
    .map(String::from)
    .to_vec();
    recorder.take();
    let mut child = spawn(
        &bins.sim,
        rendezvous,
        &args,
        &logs.join(format!("demo-{i}-sim.log")),
        None,
    )?;
    // A script is ≈ 2.5 s per rolling task at most; generous for a loaded machine.
    let limit = Duration::from_secs(60 + 10 * opts.rolling_tasks as u64);
    let status = match tokio::time::timeout(limit, child.wait()).await {
        Ok(s) => s.map_err(|source| RunError::Spawn {
            path: bins.sim.clone(),
            source,
        })?,
        Err(_) => {
            let _ = child.kill().await;
            return Err(LabError::Invalid(format!(
                "demonstration {i}: the sim did not finish within {} s",
                limit.as_secs()
            ))
            .into());
        }
    };
    if !status.success() {
        return Err(LabError::Invalid(format!(
            "demonstration {i}: the sim exited with {status} (log: {})",
            logs.join(format!("demo-{i}-sim.log")).display()
        ))
        .into());
    }
    // The last samples in flight.
    tokio::time::sleep(Duration::from_millis(300)).await;
    Ok(recorder.take())
}

/// Waits until `name` holds a liveliness token on the bus (`child` must not exit first).
pub(super) async fn wait_alive(
    node: &handsync_bus::Node,
    child: &mut tokio::process::Child,
    name: &str,
    limit: Duration,
) -> Result<(), RunError> {
    wait_for_tokens(node.session(), node.keys(), &[name], limit, || {
        child
            .try_wait()
            .ok()
            .flatten()
            .map(|s| format!("{name} ({s})"))
    })
    .await
}

/// The learning stage: demonstrations → segmenter → plan.
pub async fn learn(opts: &GaitingOptions) -> Result<LearnedPlan, RunError> {
    if opts.demos == 0 || opts.rolling_tasks == 0 || opts.trials == 0 || opts.iterations < 2 {
        return Err(LabError::Invalid(
            "finger gaiting needs ≥ 1 demonstration, ≥ 1 rolling task, ≥ 1 trial, ≥ 2 sweeps"
                .into(),
        )
        .into());
    }
    let bins = Binaries::locate()?;
    let segmenter = bins
        .segmenter
        .clone()
        .ok_or_else(|| RunError::MissingBinary {
            name: "handsync-segmenter".into(),
            path: bins.sim.with_file_name("handsync-segmenter"),
        })?;
    let logs = opts.out.join("logs");
    let demo_dir = opts.out.join("demonstrations");
    let plans_dir = opts.out.join("segmenter");
    for d in [&logs, &demo_dir, &plans_dir] {
        std::fs::create_dir_all(d).map_err(LabError::io(d))?;
    }
    // Demonstrations of an earlier run must not join this one.
    if let Ok(entries) = std::fs::read_dir(&demo_dir) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().ends_with(".csv") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    let (node, rendezvous) = super::lab_bus::open(&opts.hand, opts.listen.as_deref(), 0).await?;
    let recorder = Recorder::declare(&node).await?;
    let hand = HandModel::allegro_left();
    let t0 = Instant::now();
    let mut demonstrations = Vec::new();
    for i in 0..opts.demos {
        let recording = demonstrate(&bins, &rendezvous, &recorder, opts, i, &logs).await?;
        let name = format!("demo-{i}");
        let (demo, stats) = recording.assemble(&name, &hand)?;
        demo.write(&demo_dir)
            .map_err(|e| LabError::Invalid(format!("writing {name}: {e}")))?;
        println!(
            "demonstration {name}: {} motion-capture and {} pressure samples ({:.1} s)",
            stats.mocap,
            stats.pressure,
            demo.mocap.last().map_or(0.0, |s| s.t)
        );
        demonstrations.push((name, stats));
    }
    let demo_wall_s = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let job_id = format!("finger-gaiting-s{}", opts.seed);
    let outcome_path = plans_dir.join(format!("{job_id}.json"));
    let _ = std::fs::remove_file(&outcome_path);
    let serve_args: Vec<String> = [
        "serve",
        "--instance",
        "lab",
        "--plans-dir",
        &plans_dir.to_string_lossy(),
    ]
    .map(String::from)
    .to_vec();
    let server = spawn(
        &segmenter,
        &rendezvous,
        &serve_args,
        &logs.join("segmenter.log"),
        None,
    )?;
    let mut children = vec![("segmenter", server)];
    let result = async {
        wait_alive(
            &node,
            &mut children[0].1,
            "segmenter",
            Duration::from_secs(30),
        )
        .await?;
        let plan_path = opts.out.join("plan.pb");
        let submit_args: Vec<String> = [
            "submit",
            "--demo",
            &demo_dir.to_string_lossy(),
            "--trials",
            &opts.trials.to_string(),
            "--iterations",
            &opts.iterations.to_string(),
            "--seed",
            &opts.seed.to_string(),
            "--job-id",
            &job_id,
            "--plan",
            &plan_path.to_string_lossy(),
        ]
        .map(String::from)
        .to_vec();
        let log = logs.join("segmenter-submit.log");
        let mut submit = spawn(&segmenter, &rendezvous, &submit_args, &log, None)?;
        let status = submit.wait().await.map_err(|source| RunError::Spawn {
            path: segmenter.clone(),
            source,
        })?;
        if !status.success() {
            return Err(RunError::from(LabError::Invalid(format!(
                "segmentation job {job_id} failed ({status}; log: {})",
                log.display()
            ))));
        }
        Ok(plan_path)
    }
    .await;
    stop_children(&mut children, Duration::from_secs(5)).await;
    let _ = node.stop().await;
    let plan_path = result?;
    let outcome = JobOutcome::load_json(&outcome_path)
        .map_err(|e| LabError::Invalid(format!("{}: {e}", outcome_path.display())))?;
    Ok(LearnedPlan {
        demonstrations,
        outcome,
        outcome_path,
        plan_path,
        demo_wall_s,
        segment_wall_s: t1.elapsed().as_secs_f64(),
    })
}

/// The execution stage: `replicates` runs of `plan` (Table III) with `perturbation`, each on
/// a fresh stack. Files of a perturbed run are named `gaiting-<perturbation>-<r>.*`.
pub async fn execute(
    opts: &GaitingOptions,
    plan: &handsync_segmenter::TaskPlan,
    replicates: u32,
    settings: crate::gaiting::ExecutionSettings,
    perturbation: crate::gaiting::Perturbation,
) -> Result<Vec<super::gaiting_run::GaitingTrial>, RunError> {
    let stem = perturbation.file_stem();
    let bins = Binaries::locate()?;
    let logs = opts.out.join("logs");
    std::fs::create_dir_all(&logs).map_err(LabError::io(&logs))?;
    let (node, rendezvous) = super::lab_bus::open(&opts.hand, opts.listen.as_deref(), 0).await?;
    let mut trials = Vec::new();
    for r in 0..replicates {
        let seed = opts.seed.wrapping_mul(1000).wrapping_add(u64::from(r));
        let t = super::gaiting_run::run_replicate(
            &node,
            &rendezvous,
            &bins,
            plan,
            settings,
            perturbation,
            r + 1,
            seed,
            &logs,
            opts.record
                .then(|| opts.out.join("mcap").join(format!("{stem}-{}.mcap", r + 1)))
                .as_deref(),
        )
        .await;
        match t {
            Ok(t) => {
                let csv = opts.out.join(format!("{stem}-{}.csv", t.replicate));
                let mut text = String::from("t,roll_deg,fingers_in_contact,segment\n");
                for (time, roll, touching) in &t.series {
                    let seg = t
                        .segments
                        .iter()
                        .find(|l| l.start_t <= *time && *time < l.end_t)
                        .map_or(String::new(), |l| format!("{}/{}", l.task + 1, l.segment));
                    text.push_str(&format!(
                        "{time:.3},{:.3},{touching},{seg}\n",
                        roll.to_degrees()
                    ));
                }
                std::fs::write(&csv, text).map_err(LabError::io(&csv))?;
                let png = opts.out.join(format!("{stem}-{}.png", t.replicate));
                let title = format!(
                    "{}, replicate {}: roll about the plan's axis and each finger's role",
                    perturbation.condition(),
                    t.replicate
                );
                if let Err(e) = crate::gaiting::roll_and_roles(&t.series, &t.roles, &title, &png) {
                    eprintln!("replicate {}: no figure: {e}", t.replicate);
                }
                println!(
                    "{} replicate {}: rolls {} (plan {:.1}°){}{}{} ({:.0} s)",
                    perturbation.condition(),
                    t.replicate,
                    t.task_rolls
                        .iter()
                        .map(|r| format!("{:.1}°", r.to_degrees()))
                        .collect::<Vec<_>>()
                        .join(", "),
                    t.planned_roll.to_degrees(),
                    if t.dropped { ", dropped" } else { "" },
                    if t.stance_moves.is_empty() {
                        String::new()
                    } else {
                        format!(
                            ", stance moves: {}",
                            t.stance_moves
                                .iter()
                                .map(|&i| handsync_hand::Finger::ALL[i].name())
                                .collect::<Vec<_>>()
                                .join(" ")
                        )
                    },
                    t.aborted
                        .as_ref()
                        .map_or(String::new(), |a| format!(", aborted: {a}")),
                    t.wall_s
                );
                trials.push(t);
            }
            Err(e) => {
                let _ = node.stop().await;
                return Err(e);
            }
        }
    }
    let _ = node.stop().await;
    Ok(trials)
}
