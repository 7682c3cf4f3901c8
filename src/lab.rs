//! `handsync lab <experiment>`: the command-line face of `handsync-lab` (the runner lives
//! there; this only turns flags into [`LabOptions`] and prints the table).

use anyhow::{Result, bail};
use handsync_bus::BusConfig;
use handsync_lab::service::{LabOptions, Stepping, run};
use handsync_lab::{Controller, Experiment, InHandTask, LabObject, Protocol};
use std::io::IsTerminal;
use std::path::PathBuf;

/// `handsync lab` flags.
#[derive(Debug, clap::Args)]
pub struct LabArgs {
    /// wrist-rotation (Table I, Fig 12) or in-hand (Table II, Fig 15).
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
    /// Also start the dashboard on the run's bus.
    #[arg(long)]
    pub monitor_http: Option<std::net::SocketAddr>,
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
                ..base
            }
        },
        hand: bus.hand.clone(),
        listen: bus.layer.listen.as_ref().and_then(|l| l.first().cloned()),
        monitor_http: a.monitor_http.map(|h| h.to_string()),
        progress_bar: std::io::stderr().is_terminal(),
    })
}

/// Runs the experiment, prints its table and where the report is.
pub async fn lab(a: &LabArgs, bus: &BusConfig) -> Result<()> {
    let outcome = run(options(a, bus)?).await?;
    println!("\n{}", outcome.table);
    let walls: Vec<String> = outcome
        .info
        .wall_s
        .iter()
        .map(|(c, s)| format!("{} {:.1} min", c.name(), s / 60.0))
        .collect();
    println!("wall time: {}", walls.join(", "));
    println!(
        "report: {} (figure {}, every trial in {})",
        outcome.written.report.display(),
        outcome.written.figure.display(),
        outcome.written.trials.display()
    );
    Ok(())
}
