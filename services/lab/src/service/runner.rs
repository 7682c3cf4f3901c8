//! `handsync lab <experiment>`: every object (and task) with every controller, attempts until
//! the replicates succeeded or the attempts run out, the outputs rewritten after each cell.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use handsync_bus::Qos;
use handsync_proto::v1 as pb;
use tokio::process::Child;

use super::binaries::Binaries;
use super::error::RunError;
use super::progress::Progress;
use super::stack::{Stepping, stop_children};
use super::trial_run::{Outputs, TrialSpec, run_trial};
use crate::criteria::Verdict;
use crate::protocol::{Controller, Experiment, InHandTask, LabObject, Protocol};
use crate::report::{self, RunInfo, Written};
use crate::trial::TrialResult;
use crate::variation::Variation;

/// Everything `handsync lab` was asked for.
#[derive(Debug, Clone)]
pub struct LabOptions {
    /// The experiment.
    pub experiment: Experiment,
    /// The objects.
    pub objects: Vec<LabObject>,
    /// In hand: only these tasks (default all three).
    pub tasks: Option<Vec<InHandTask>>,
    /// The low-level controllers.
    pub controllers: Vec<Controller>,
    /// Successes wanted per cell.
    pub replicates: u32,
    /// Attempts allowed per cell.
    pub max_attempts: u32,
    /// How the sim advances.
    pub stepping: Stepping,
    /// Seed of the replicates' variations.
    pub seed: u64,
    /// An MCAP file per trial under `out/mcap/`.
    pub record: bool,
    /// The adaptive controller's initial guess (a gains file, `models/controller/` format);
    /// `None`: zero gains.
    pub initial_gains: Option<PathBuf>,
    /// Algorithm 1's warm start: each adaptive trial starts from the gains the previous judged
    /// trial of its cell (object, task) ended with, kept under `out/gains/`; the first starts
    /// from `initial_gains`.
    pub warm_start: bool,
    /// Output folder.
    pub out: PathBuf,
    /// The schedule of a trial (simulated seconds).
    pub protocol: Protocol,
    /// The hand's name on the bus.
    pub hand: String,
    /// The rendezvous the runner listens on (None: a free loopback port).
    pub listen: Option<String>,
    /// Also start `handsync-monitor` on the run's bus, serving here.
    pub monitor_http: Option<String>,
    /// Draw the progress bar (a terminal); otherwise one line per trial.
    pub progress_bar: bool,
}

/// What a run produced.
#[derive(Debug)]
pub struct RunOutcome {
    /// Every trial, in the order run.
    pub trials: Vec<TrialResult>,
    /// What was run.
    pub info: RunInfo,
    /// The files written.
    pub written: Written,
    /// The results table.
    pub table: String,
}

/// The initial gains of an adaptive trial and where it keeps its final ones (`--warm-start`).
fn gains_of(spec: TrialSpec, opts: &LabOptions, cell: &std::path::Path) -> TrialSpec {
    if spec.controller != Controller::Adaptive {
        return spec;
    }
    let (initial_gains, keep_gains) = if opts.warm_start {
        let initial = if cell.exists() {
            Some(cell.to_path_buf())
        } else {
            opts.initial_gains.clone()
        };
        (initial, Some(cell.to_path_buf()))
    } else {
        (opts.initial_gains.clone(), None)
    };
    TrialSpec {
        initial_gains,
        keep_gains,
        ..spec
    }
}

#[allow(clippy::too_many_arguments)] // one field of LabStatus each
fn status(
    opts: &LabOptions,
    object: LabObject,
    task: Option<InHandTask>,
    controller: Controller,
    attempt: u32,
    successes: u32,
    phase: &str,
    verdict: &str,
) -> pb::LabStatus {
    pb::LabStatus {
        header: None,
        experiment: opts.experiment.name().into(),
        object: object.scene().into(),
        task: task.map_or(String::new(), |t| t.name().into()),
        controller: controller.name().into(),
        attempt,
        successes,
        replicates: opts.replicates,
        max_attempts: opts.max_attempts,
        phase: phase.into(),
        verdict: verdict.into(),
    }
}

/// Runs the experiment and writes its outputs under `opts.out`.
pub async fn run(opts: LabOptions) -> Result<RunOutcome, RunError> {
    opts.protocol.check()?;
    if opts.replicates == 0 || opts.max_attempts < opts.replicates {
        return Err(crate::LabError::Invalid(format!(
            "--replicates {} and --max-attempts {}: need 1 ≤ replicates ≤ max attempts",
            opts.replicates, opts.max_attempts
        ))
        .into());
    }
    let bins = Binaries::locate()?;
    let logs = opts.out.join("logs");
    std::fs::create_dir_all(&logs).map_err(crate::LabError::io(&logs))?;
    let mcap = opts.out.join("mcap");
    if opts.record {
        std::fs::create_dir_all(&mcap).map_err(crate::LabError::io(&mcap))?;
        if bins.handsync.is_none() {
            eprintln!("--record: no handsync binary beside the services; trials are not recorded");
        }
    }
    let (node, rendezvous) = super::lab_bus::open(&opts.hand, opts.listen.as_deref()).await?;
    let status_pub = node
        .publisher::<pb::LabStatus>(&node.keys().lab_status(), Qos::Reliable)
        .await?;
    let (status_tx, mut status_rx) = tokio::sync::mpsc::channel::<pb::LabStatus>(64);
    let status_task = tokio::spawn(async move {
        while let Some(m) = status_rx.recv().await {
            let _ = status_pub.put(m).await;
        }
    });
    let outputs = Outputs::declare(&node).await?;
    let mut monitor: Vec<(&'static str, Child)> = vec![];
    if let (Some(http), Some(bin)) = (&opts.monitor_http, &bins.monitor) {
        let child = tokio::process::Command::new(bin)
            .args(["--connect", &rendezvous, "--http", http])
            .stdout(std::process::Stdio::null())
            .kill_on_drop(true)
            .spawn()
            .map_err(|source| RunError::Spawn {
                path: bin.clone(),
                source,
            })?;
        monitor.push(("monitor", child));
        println!("handsync lab: dashboard at http://{http}/");
    }
    println!(
        "handsync lab {}: bus rendezvous {rendezvous} (watch: handsync --connect {rendezvous} bus echo 'handsync/{}/lab/status')",
        opts.experiment, opts.hand
    );

    let tasks: Vec<Option<InHandTask>> = match (&opts.tasks, opts.experiment) {
        (Some(t), Experiment::InHand) => t.iter().copied().map(Some).collect(),
        _ => opts.experiment.tasks(),
    };
    let cells = (opts.objects.len() * tasks.len() * opts.controllers.len()) as u32;
    let progress = Progress::new(
        opts.experiment.name(),
        cells * opts.replicates,
        opts.progress_bar,
    );
    let mut trials: Vec<TrialResult> = Vec::new();
    let mut wall = Vec::new();
    let mut done = 0u32;
    // Ctrl-C or SIGTERM: the running trial stops its services, the run writes what it has.
    let interrupted = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = interrupted.clone();
    let watcher = tokio::spawn(async move {
        let mut term =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).ok();
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = async { match term.as_mut() { Some(t) => { t.recv().await; } None => std::future::pending().await } } => {}
        }
        flag.store(true, std::sync::atomic::Ordering::Relaxed);
    });
    let mut info = RunInfo {
        experiment: opts.experiment,
        controllers: opts.controllers.clone(),
        replicates: opts.replicates,
        max_attempts: opts.max_attempts,
        stepping: opts.stepping.name().into(),
        seed: opts.seed,
        protocol: opts.protocol,
        adaptive_start: format!(
            "{}{}",
            opts.initial_gains
                .as_deref()
                .map_or("zero gains".to_string(), |p| p.display().to_string()),
            if opts.warm_start {
                ", warm start (Algorithm 1)"
            } else {
                ""
            }
        ),
        wall_s: vec![],
    };
    for &controller in &opts.controllers {
        let t_controller = Instant::now();
        for &object in &opts.objects {
            for &task in &tasks {
                let mut successes = 0;
                let mut attempt = 0;
                let cell_gains = opts.out.join("gains").join(format!(
                    "{}{}.json",
                    object.scene(),
                    task.map_or(String::new(), |t| format!("-{}", t.name()))
                ));
                // A warm start begins at the run's initial guess, not at an earlier run's.
                let _ = std::fs::remove_file(&cell_gains);
                while successes < opts.replicates
                    && attempt < opts.max_attempts
                    && !interrupted.load(std::sync::atomic::Ordering::Relaxed)
                {
                    attempt += 1;
                    let spec = TrialSpec {
                        experiment: opts.experiment,
                        object,
                        task,
                        controller,
                        attempt,
                        variation: Variation::draw(
                            opts.seed,
                            opts.experiment,
                            object,
                            task,
                            attempt,
                            &opts.protocol,
                        ),
                        protocol: opts.protocol,
                        stepping: opts.stepping,
                        record: None,
                        initial_gains: None,
                        keep_gains: None,
                    };
                    let spec = gains_of(spec, &opts, &cell_gains);
                    let spec = TrialSpec {
                        record: opts
                            .record
                            .then(|| mcap.join(format!("{}.mcap", spec.slug()))),
                        ..spec
                    };
                    let what = format!(
                        "{} {}{} attempt {attempt} ({successes}/{} held)",
                        controller.name(),
                        object.scene(),
                        task.map_or(String::new(), |t| format!(" {}", t.name())),
                        opts.replicates
                    );
                    let mut last_status = Instant::now() - Duration::from_secs(5);
                    let result = run_trial(
                        &node,
                        &outputs,
                        &rendezvous,
                        &bins,
                        &spec,
                        &logs,
                        &interrupted,
                        |phase| {
                            progress.draw(done, &format!("{what} · {phase}"));
                            if last_status.elapsed() > Duration::from_millis(200) {
                                last_status = Instant::now();
                                let m = status(
                                    &opts, object, task, controller, attempt, successes, phase, "",
                                );
                                let _ = status_tx.try_send(m);
                            }
                        },
                    )
                    .await;
                    let result = match result {
                        Ok(r) => r,
                        Err(e) => {
                            progress.line(&format!("{what}: trial failed to run: {e}"));
                            aborted(&spec, e.to_string())
                        }
                    };
                    if result.succeeded() {
                        successes += 1;
                        done += 1;
                    }
                    progress.line(&format!(
                        "{what}: {} (max displacement {:.1} mm{}, {:.1} s)",
                        result.verdict,
                        result.max_displacement * 1e3,
                        if result.tracking_error_pct.is_finite() {
                            format!(", error {:.1} %", result.tracking_error_pct)
                        } else {
                            String::new()
                        },
                        result.wall_s
                    ));
                    let _ = status_tx
                        .send(status(
                            &opts,
                            object,
                            task,
                            controller,
                            attempt,
                            successes,
                            "judged",
                            &result.verdict.to_string(),
                        ))
                        .await;
                    trials.push(result);
                }
                info.wall_s = wall
                    .iter()
                    .copied()
                    .chain([(controller, t_controller.elapsed().as_secs_f64())])
                    .collect();
                report::write_all(&opts.out, &info, &trials)?;
            }
        }
        wall.push((controller, t_controller.elapsed().as_secs_f64()));
    }
    info.wall_s = wall;
    watcher.abort();
    let written = report::write_all(&opts.out, &info, &trials)?;
    drop(status_tx);
    let _ = status_task.await;
    stop_children(&mut monitor, Duration::from_secs(3)).await;
    let _ = node.stop().await;
    let table = report::table(&info, &trials);
    Ok(RunOutcome {
        trials,
        info,
        written,
        table,
    })
}

fn aborted(spec: &TrialSpec, why: String) -> TrialResult {
    spec.unmeasured(Verdict::Aborted { why })
}
