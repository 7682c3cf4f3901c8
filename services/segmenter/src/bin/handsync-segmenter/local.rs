//! `segment` (local, no bus) and the demonstration/settings arguments `segment` and `submit`
//! share.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::{Context, bail};
use handsync_proto::v1 as pb;
use handsync_segmenter::{
    Demonstration, EmissionModel, ProcessedDemonstration, Progress, SegmentSettings,
    SyntheticGaiting, process_demonstration, run_protocol,
};

use crate::outcome::{outcome, print_summary};
use crate::wire::{demonstration_to, job_input, settings_to};
use handsync_segmenter::JobOutcome;

/// Which demonstrations and how to segment them.
#[derive(Debug, Clone, clap::Args)]
pub struct JobArgs {
    /// `synthetic` (labelled synthetic finger gaiting), a folder of demonstrations, or a file
    /// prefix `DIR/NAME` (reads `NAME.mocap.csv` and `NAME.pressure.csv`).
    #[arg(long)]
    pub demo: String,
    /// Synthetic: number of demonstrations.
    #[arg(long, default_value_t = 3)]
    pub demos: u64,
    /// Synthetic: gait cycles per demonstration.
    #[arg(long, default_value_t = 4)]
    pub cycles: usize,
    /// Clock ψ is resampled to (Hz).
    #[arg(long, default_value_t = 50.0)]
    pub rate: f64,
    /// Independent trials (the paper: 100).
    #[arg(long, default_value_t = 100)]
    pub trials: u32,
    /// Gibbs sweeps per trial (the paper: 2,000); the best sample is kept from the second half.
    #[arg(long, default_value_t = 2000)]
    pub iterations: u32,
    /// Job seed: trial i draws from ChaCha8(seed, stream i).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// What a state emits: `gaussian` (NIW prior), or `ar:1` / `ar:2`, switching VAR(r)
    /// emissions with an MNIW prior (the sticky HDP-AR-HMM: states that differ by how ψ moves
    /// rather than where it sits).
    #[arg(long, default_value = "gaussian")]
    pub emission: EmissionModel,
    /// Write the plan here (`segment`: the library's JSON; `submit`: handsync.v1.TaskPlan).
    #[arg(long)]
    pub plan: Option<PathBuf>,
    /// `segment`: also write the whole outcome (the service's persisted JSON form) here.
    #[arg(long)]
    pub outcome: Option<PathBuf>,
}

impl JobArgs {
    /// Library settings from the arguments.
    pub fn settings(&self) -> SegmentSettings {
        let mut s = SegmentSettings::default();
        s.observation.rate_hz = self.rate;
        s.protocol.trials = self.trials;
        s.protocol.seed = self.seed;
        s.sampler.iterations = self.iterations as usize;
        s.sampler.burn_in = s.sampler.iterations / 2;
        s.sampler.emission = self.emission;
        s
    }

    /// Loads (or generates) and processes the demonstrations.
    pub fn demonstrations(&self) -> anyhow::Result<Vec<ProcessedDemonstration>> {
        let raw = if self.demo == "synthetic" {
            (0..self.demos)
                .map(|i| {
                    SyntheticGaiting {
                        seed: 100 + i,
                        cycles: self.cycles,
                        ..Default::default()
                    }
                    .generate(&format!("synthetic-gaiting-{i}"))
                })
                .collect()
        } else {
            let p = Path::new(&self.demo);
            if p.is_dir() {
                Demonstration::load_dir(p)?
            } else {
                let dir = p.parent().unwrap_or(Path::new("."));
                let name = p
                    .file_name()
                    .and_then(|n| n.to_str())
                    .context("--demo: not a file prefix")?;
                vec![Demonstration::load(dir, name)?]
            }
        };
        if raw.is_empty() {
            bail!("no demonstrations found at {}", self.demo);
        }
        let obs = self.settings().observation;
        raw.iter()
            .map(|d| process_demonstration(d, &obs).map_err(Into::into))
            .collect()
    }

    /// The job message carrying the demonstrations and settings.
    pub fn job(&self, job_id: &str) -> anyhow::Result<pb::SegmentationJob> {
        Ok(pb::SegmentationJob {
            header: None,
            job_id: job_id.to_string(),
            demonstrations: self
                .demonstrations()?
                .iter()
                .map(demonstration_to)
                .collect(),
            settings: Some(settings_to(&self.settings())),
        })
    }
}

/// Runs the job on this machine's cores (the same path as the service: the job message is
/// built and validated exactly as a bus job is).
pub fn segment_locally(args: &JobArgs) -> anyhow::Result<JobOutcome> {
    let job = args.job("local")?;
    let input = job_input(&job).map_err(anyhow::Error::msg)?;
    let t0 = std::time::Instant::now();
    let progress = |p: Progress| {
        if let Progress::TrialDone {
            trial,
            joint_log_likelihood,
            finished,
            of,
            ..
        } = p
        {
            eprintln!(
                "trial {trial} done ({finished}/{of}): joint log-lik {joint_log_likelihood:.3}"
            );
        }
    };
    let out = run_protocol(
        &input.observations,
        &input.settings.sampler,
        &input.settings.protocol,
        &progress,
        &AtomicBool::new(false),
    )?;
    let o = outcome("local", &input, out.best, out.trials).map_err(anyhow::Error::msg)?;
    println!(
        "{} demonstrations, {} trials x {} sweeps in {:.2} s",
        job.demonstrations.len(),
        args.trials,
        args.iterations,
        t0.elapsed().as_secs_f64()
    );
    print_summary(&o);
    write_plan(&o, args.plan.as_deref())?;
    if let Some(path) = &args.outcome {
        handsync_segmenter::write_atomically(path, &serde_json::to_vec_pretty(&o)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(o)
}

/// Writes the plan, if asked for and if there is one.
pub fn write_plan(o: &JobOutcome, path: Option<&Path>) -> anyhow::Result<()> {
    if let Some(path) = path {
        match &o.plan {
            Some(plan) => {
                plan.save_json(path)?;
                println!("plan written to {}", path.display());
            }
            None => bail!("no plan to write: the demonstrations carried no kinematics"),
        }
    }
    Ok(())
}
