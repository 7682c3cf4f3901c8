//! `handsync lab <experiment>`: the command-line face of `handsync-lab` (the runner lives
//! there; this only turns flags into [`LabOptions`] and prints the table).

use anyhow::{Result, bail};
use handsync_bus::BusConfig;
use handsync_lab::gaiting::{ExecutionSettings, Perturbation, plan_summary, table_iii};
use handsync_lab::service::gaiting::{GaitingOptions, execute, learn};
use handsync_lab::service::{LabOptions, Stepping, run};
use handsync_lab::{Controller, Experiment, InHandTask, LabObject, Protocol, palm_axis};
use std::io::IsTerminal;
use std::path::PathBuf;

/// `handsync lab` flags.
#[derive(Debug, clap::Args)]
pub struct LabArgs {
    /// wrist-rotation (Table I, Fig 12), in-hand (Table II, Fig 15) or finger-gaiting
    /// (Section VII-D: demonstrations by the sim's teacher → the segmenter's plan).
    pub experiment: String,
    /// Objects (default: cuboid, tumbler, baseball, ring, and the glass in the wrist rotation).
    #[arg(long, value_delimiter = ',')]
    pub objects: Vec<String>,
    /// In hand: only these tasks (translate-20mm, rotate-30deg, rotate-45deg).
    #[arg(long, value_delimiter = ',')]
    pub tasks: Vec<String>,
    /// Successes wanted per object (and task) and controller.
    #[arg(long, default_value_t = 10)]
    pub replicates: u32,
    /// Attempts at most per object (and task) and controller (default 2 × replicates).
    #[arg(long)]
    pub max_attempts: Option<u32>,
    /// adaptive, passive-ds, or both (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "adaptive,passive-ds")]
    pub controller: Vec<String>,
    /// lockstep or realtime.
    #[arg(long, default_value = "lockstep")]
    pub stepping: String,
    /// Base seed of the replicates' variation.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// An MCAP recording of every trial (under OUT/mcap/).
    #[arg(long)]
    pub record: bool,
    /// Algorithm 1's warm start: an adaptive trial starts from the gains its cell's previous
    /// trial ended with (OUT/gains/); without it every trial starts from zero gains.
    #[arg(long)]
    pub warm_start: bool,
    /// The adaptive controller's initial gains: a gains file, or `zero` (default: the trained
    /// `models/controller/gains-left.json` when present, under HANDSYNC_MODELS_DIR or the
    /// current folder, as the controller itself loads it).
    #[arg(long)]
    pub gains: Option<String>,
    /// Output folder (default out/lab/<experiment>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The short protocol of the smoke tests.
    #[arg(long)]
    pub smoke: bool,
    /// In hand: the grasp service's object gain (1/s) of the desired object velocity DS
    /// (Eq. 17's ζ̇_o^d); default the protocol's.
    #[arg(long)]
    pub object_gain: Option<f64>,
    /// The nominal hand-over time after the controller's first ACTIVE command (s; each
    /// replicate varies it by ±0.3 s); default the protocol's.
    #[arg(long)]
    pub release_after: Option<f64>,
    /// In hand: δ of Eq. 17 (s); default the protocol's.
    #[arg(long)]
    pub delta: Option<f64>,
    /// In hand: the translation's direction, a signed palm axis (x, -x, y, -y, z, -z;
    /// default the protocol's).
    #[arg(long, allow_hyphen_values = true)]
    pub translation_axis: Option<String>,
    /// In hand: the rotations' axis, a signed palm axis (default the protocol's).
    #[arg(long, allow_hyphen_values = true)]
    pub rotation_axis: Option<String>,
    /// Cells (object, task, controller) run at once, each on its own isolated bus with its
    /// own services; a cell's attempts stay in order. Lockstep trials wait for their own
    /// services only, so their results do not depend on it (default 2).
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// Also start the dashboard on the run's bus.
    #[arg(long)]
    pub monitor_http: Option<std::net::SocketAddr>,
    /// Finger gaiting: before a lift that leaves the object resting on its lower face's
    /// contacts alone, move one of them so that its centre lies this far inside their support
    /// polygon (mm; 0, the default: no stance check). See services/lab/README.md.
    #[arg(long, default_value_t = 0.0)]
    pub stance_margin: f64,
    /// Finger gaiting: demonstrations the sim's teacher makes (one seed each).
    #[arg(long, default_value_t = 5)]
    pub demos: u32,
    /// Finger gaiting: rolling tasks per demonstration.
    #[arg(long, default_value_t = 4)]
    pub rolling_tasks: usize,
    /// Finger gaiting: segmenter trials (the paper: 100).
    #[arg(long, default_value_t = 20)]
    pub trials: u32,
    /// Finger gaiting: Gibbs sweeps per trial (the paper: 2,000).
    #[arg(long, default_value_t = 1000)]
    pub iterations: u32,
    /// Finger gaiting: execute this learned plan (a segmentation outcome JSON, as the
    /// learning stage writes under OUT/segmenter/) instead of learning one first.
    #[arg(long)]
    pub plan: Option<PathBuf>,
    /// Finger gaiting: only learn the plan; do not run it.
    #[arg(long)]
    pub learn_only: bool,
    /// Finger gaiting: the perturbations of Fig. 18, each its own run of the replicates
    /// (none, thumb, pendulum, object-ring, or all).
    #[arg(long, value_delimiter = ',', default_value = "none")]
    pub perturbations: Vec<String>,
}

/// `--gains`: a file, `zero`, or the trained gains the controller would load by default.
fn initial_gains(arg: Option<&str>) -> Result<Option<PathBuf>> {
    match arg {
        Some("zero") => Ok(None),
        Some(file) => {
            let p = PathBuf::from(file);
            if !p.is_file() {
                bail!("--gains {file}: no such file (a gains file, or `zero`)");
            }
            Ok(Some(p))
        }
        None => {
            let models = std::env::var_os("HANDSYNC_MODELS_DIR")
                .map(PathBuf::from)
                .unwrap_or_else(|| PathBuf::from("models"));
            let p = models.join("controller").join("gains-left.json");
            Ok(p.is_file().then_some(p))
        }
    }
}

fn options(a: &LabArgs, bus: &BusConfig) -> Result<LabOptions> {
    let experiment = Experiment::parse(&a.experiment)?;
    let objects = if a.objects.is_empty() {
        experiment.default_objects()
    } else {
        a.objects
            .iter()
            .map(|o| LabObject::parse(o))
            .collect::<Result<_, _>>()?
    };
    let tasks = if a.tasks.is_empty() {
        None
    } else {
        Some(
            a.tasks
                .iter()
                .map(|t| InHandTask::parse(t))
                .collect::<Result<Vec<_>, _>>()?,
        )
    };
    let controllers = a
        .controller
        .iter()
        .map(|c| Controller::parse(c))
        .collect::<Result<Vec<_>, _>>()?;
    let stepping = match a.stepping.as_str() {
        "lockstep" => Stepping::Lockstep,
        "realtime" => Stepping::Realtime,
        other => bail!("--stepping {other:?}: expected lockstep or realtime"),
    };
    Ok(LabOptions {
        experiment,
        objects,
        tasks,
        controllers,
        replicates: a.replicates,
        max_attempts: a.max_attempts.unwrap_or(2 * a.replicates),
        stepping,
        seed: a.seed,
        record: a.record,
        warm_start: a.warm_start,
        initial_gains: initial_gains(a.gains.as_deref())?,
        out: a
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out/lab").join(experiment.name())),
        protocol: {
            let base = if a.smoke {
                Protocol::smoke()
            } else {
                Protocol::full()
            };
            Protocol {
                object_gain: a.object_gain.unwrap_or(base.object_gain),
                delta_s: a.delta.unwrap_or(base.delta_s),
                release_after: a.release_after.unwrap_or(base.release_after),
                translation_axis: match &a.translation_axis {
                    Some(n) => palm_axis(n)?,
                    None => base.translation_axis,
                },
                rotation_axis: match &a.rotation_axis {
                    Some(n) => palm_axis(n)?,
                    None => base.rotation_axis,
                },
                ..base
            }
        },
        hand: bus.hand.clone(),
        listen: bus.layer.listen.as_ref().and_then(|l| l.first().cloned()),
        monitor_http: a.monitor_http.map(|h| h.to_string()),
        progress_bar: std::io::stderr().is_terminal(),
        jobs: a.jobs,
    })
}

/// `handsync lab finger-gaiting`: demonstrations → segmenter → plan, printed.
async fn finger_gaiting(a: &LabArgs, bus: &BusConfig) -> Result<()> {
    let opts = GaitingOptions {
        demos: a.demos,
        rolling_tasks: a.rolling_tasks,
        seed: a.seed,
        trials: a.trials,
        iterations: a.iterations,
        out: a
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out/lab/finger-gaiting")),
        hand: bus.hand.clone(),
        listen: bus.layer.listen.as_ref().and_then(|l| l.first().cloned()),
        record: a.record,
    };
    let plan = match &a.plan {
        Some(path) => {
            let outcome = handsync_segmenter::JobOutcome::load_json(path)?;
            println!("plan from {}:\n{}", path.display(), plan_summary(&outcome));
            outcome
                .plan
                .ok_or_else(|| anyhow::anyhow!("{}: the outcome has no plan", path.display()))?
        }
        None => {
            let learned = learn(&opts).await?;
            println!("\n{}", plan_summary(&learned.outcome));
            println!(
                "wall time: demonstrations {:.1} s, segmentation {:.1} s",
                learned.demo_wall_s, learned.segment_wall_s
            );
            println!(
                "plan: {} (handsync.v1.TaskPlan), outcome with the library plan: {}",
                learned.plan_path.display(),
                learned.outcome_path.display()
            );
            learned
                .outcome
                .plan
                .ok_or_else(|| anyhow::anyhow!("the segmentation produced no plan"))?
        }
    };
    let perturbations = perturbations(&a.perturbations)?;
    if a.learn_only {
        return Ok(());
    }
    if !(a.stance_margin.is_finite() && a.stance_margin >= 0.0) {
        bail!("--stance-margin must be ≥ 0 mm");
    }
    let settings = ExecutionSettings {
        tasks: a.rolling_tasks,
        stance_margin_m: a.stance_margin * 1e-3,
        ..Default::default()
    };
    let mut report = String::from("# Table III: successful rolling tasks\n\n");
    for p in perturbations {
        let t0 = std::time::Instant::now();
        let trials = execute(&opts, &plan, a.replicates, settings, p).await?;
        let success: Vec<Vec<bool>> = trials.iter().map(|t| t.task_success.clone()).collect();
        let table = table_iii(p.condition(), &success, a.rolling_tasks);
        let wall = format!(
            "wall time ({}): execution {:.1} min",
            p.condition(),
            t0.elapsed().as_secs_f64() / 60.0
        );
        println!("\n{table}\n{wall}");
        report.push_str(&format!("{table}\n{wall}\n\n"));
    }
    let path = opts.out.join("table-iii.md");
    std::fs::write(&path, report)?;
    println!("Table III: {}", path.display());
    Ok(())
}

/// `--perturbations`: names, or `all`.
fn perturbations(names: &[String]) -> Result<Vec<Perturbation>> {
    if names.iter().any(|n| n == "all") {
        return Ok(Perturbation::ALL.to_vec());
    }
    Ok(names
        .iter()
        .map(|n| Perturbation::named(n))
        .collect::<Result<Vec<_>, _>>()?)
}

/// Runs the experiment, prints its table and where the report is. SIGINT or SIGTERM stops it:
/// the run is dropped, and with it every service it started (they are killed on drop), instead
/// of the process dying and leaving them running.
pub async fn lab(a: &LabArgs, bus: &BusConfig) -> Result<()> {
    let shutdown = handsync_bus::cli::shutdown_signal();
    tokio::select! {
        r = run_lab(a, bus) => r,
        _ = shutdown => bail!("interrupted: the experiment's services were stopped"),
    }
}

async fn run_lab(a: &LabArgs, bus: &BusConfig) -> Result<()> {
    if a.experiment == "finger-gaiting" {
        return finger_gaiting(a, bus).await;
    }
    let outcome = run(options(a, bus)?).await?;
    println!("\n{}", outcome.table);
    println!(
        "wall time: {}",
        handsync_lab::report::wall_time(&outcome.info)
    );
    println!(
        "report: {} (figure {}, every trial in {})",
        outcome.written.report.display(),
        outcome.written.figure.display(),
        outcome.written.trials.display()
    );
    Ok(())
}
