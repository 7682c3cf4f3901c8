//! `handsync lab <experiment>`: every object (and task) with every controller, attempts until
//! the replicates succeeded or the attempts run out, the outputs rewritten after each cell.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::{Duration, Instant};

use handsync_bus::Qos;
use handsync_proto::v1 as pb;
use tokio::process::Child;

use super::binaries::Binaries;
use super::cell::{Cell, CellContext, LabBus, run_cell};
use super::error::RunError;
use super::progress::Progress;
use super::stack::{Stepping, stop_children};
use super::trial_run::Outputs;
use crate::protocol::{Controller, Experiment, InHandTask, LabObject, Protocol};
use crate::report::{self, RunInfo, Written};
use crate::trial::TrialResult;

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
    /// Cells run at once, each on its own isolated bus with its own services (≥ 1). A cell's
    /// attempts stay in order (the warm start carries gains from one to the next).
    pub jobs: usize,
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
    if opts.jobs == 0 {
        return Err(crate::LabError::Invalid("--jobs 0: need at least one".into()).into());
    }
    // One isolated bus per job; the first listens where the user asked (--listen).
    let mut buses = Vec::with_capacity(opts.jobs);
    for j in 0..opts.jobs {
        let listen = if j == 0 { opts.listen.as_deref() } else { None };
        let (node, rendezvous) = super::lab_bus::open(&opts.hand, listen, j).await?;
        let outputs = Outputs::declare(&node).await?;
        buses.push(LabBus {
            node,
            outputs,
            rendezvous,
        });
    }
    let first = &buses[0];
    let status_pub = first
        .node
        .publisher::<pb::LabStatus>(&first.node.keys().lab_status(), Qos::Reliable)
        .await?;
    let (status_tx, mut status_rx) = tokio::sync::mpsc::channel::<pb::LabStatus>(64);
    let status_task = tokio::spawn(async move {
        while let Some(m) = status_rx.recv().await {
            let _ = status_pub.put(m).await;
        }
    });
    let mut monitor: Vec<(&'static str, Child)> = vec![];
    if let (Some(http), Some(bin)) = (&opts.monitor_http, &bins.monitor) {
        let child = tokio::process::Command::new(bin)
            .args(["--connect", &first.rendezvous, "--http", http])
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
    for (j, bus) in buses.iter().enumerate() {
        let job = if opts.jobs > 1 {
            format!(" (job {j})")
        } else {
            String::new()
        };
        println!(
            "handsync lab {}{job}: bus rendezvous {} (watch: handsync --connect {} bus echo 'handsync/{}/lab/status')",
            opts.experiment, bus.rendezvous, first.rendezvous, opts.hand
        );
    }

    let tasks: Vec<Option<InHandTask>> = match (&opts.tasks, opts.experiment) {
        (Some(t), Experiment::InHand) => t.iter().copied().map(Some).collect(),
        _ => opts.experiment.tasks(),
    };
    let cells = Cell::all(&opts.controllers, &opts.objects, &tasks);
    let progress = Progress::new(
        opts.experiment.name(),
        cells.len() as u32 * opts.replicates,
        opts.progress_bar,
    );
    // Ctrl-C or SIGTERM: the running trials stop their services, the run writes what it has.
    let interrupted = std::sync::Arc::new(AtomicBool::new(false));
    let flag = interrupted.clone();
    let watcher = tokio::spawn(async move {
        let mut term =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).ok();
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = async { match term.as_mut() { Some(t) => { t.recv().await; } None => std::future::pending().await } } => {}
        }
        flag.store(true, Ordering::Relaxed);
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
        jobs: opts.jobs,
        wall_s: 0.0,
        cell_wall_s: vec![],
    };
    let started = Instant::now();
    let done = AtomicU32::new(0);
    let ctx = CellContext {
        opts: &opts,
        bins: &bins,
        logs: &logs,
        mcap: &mcap,
        interrupted: &interrupted,
        progress: &progress,
        done: &done,
        status: &status_tx,
    };
    // The cells wait in order; each job takes the next when its last is done. Results are
    // kept in the run's order whatever order the jobs finish them in.
    let queue = Mutex::new(cells.iter().copied().collect::<VecDeque<Cell>>());
    let finished: Mutex<Vec<(Cell, Vec<TrialResult>, f64)>> = Mutex::new(Vec::new());
    let write_error: Mutex<Option<RunError>> = Mutex::new(None);
    let workers = buses.iter().enumerate().map(|(j, bus)| {
        let (ctx, queue, finished, info, write_error) =
            (&ctx, &queue, &finished, &info, &write_error);
        async move {
            loop {
                let Some(cell) = queue.lock().expect("cell queue").pop_front() else {
                    break;
                };
                if ctx.interrupted.load(Ordering::Relaxed) {
                    break;
                }
                let (trials, wall) =
                    run_cell(ctx, bus, cell, (ctx.opts.jobs > 1).then_some(j)).await;
                let mut f = finished.lock().expect("finished cells");
                f.push((cell, trials, wall));
                // Every finished cell rewrites the outputs, so an interrupted run keeps them.
                let (info_now, all) = collect(info, &f, started);
                if let Err(e) = report::write_all(&ctx.opts.out, &info_now, &all) {
                    write_error
                        .lock()
                        .expect("write error")
                        .get_or_insert(e.into());
                }
            }
        }
    });
    futures::future::join_all(workers).await;
    watcher.abort();
    if let Some(e) = write_error.into_inner().expect("write error") {
        return Err(e);
    }
    let finished = finished.into_inner().expect("finished cells");
    let (info_now, trials) = collect(&info, &finished, started);
    info = info_now;
    let written = report::write_all(&opts.out, &info, &trials)?;
    drop(status_tx);
    let _ = status_task.await;
    stop_children(&mut monitor, Duration::from_secs(3)).await;
    for bus in buses {
        let _ = bus.node.stop().await;
    }
    let table = report::table(&info, &trials);
    Ok(RunOutcome {
        trials,
        info,
        written,
        table,
    })
}

/// The finished cells' trials in the run's order, and the run's wall times so far: in all,
/// and per controller the sum of its cells' (with several jobs they overlap).
fn collect(
    info: &RunInfo,
    finished: &[(Cell, Vec<TrialResult>, f64)],
    started: Instant,
) -> (RunInfo, Vec<TrialResult>) {
    let mut sorted: Vec<&(Cell, Vec<TrialResult>, f64)> = finished.iter().collect();
    sorted.sort_by_key(|(c, _, _)| c.order);
    let trials = sorted
        .iter()
        .flat_map(|(_, t, _)| t.iter().cloned())
        .collect();
    let cell_wall_s = info
        .controllers
        .iter()
        .map(|&c| {
            let s = sorted
                .iter()
                .filter(|(cell, _, _)| cell.controller == c)
                .map(|(_, _, w)| w)
                .sum();
            (c, s)
        })
        .collect();
    (
        RunInfo {
            wall_s: started.elapsed().as_secs_f64(),
            cell_wall_s,
            ..info.clone()
        },
        trials,
    )
}
