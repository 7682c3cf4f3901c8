//! End-to-end run on labelled synthetic finger gaiting (what `handsync segment --demo
//! synthetic` will do): generate demonstrations, optionally write them in the documented file
//! format and read them back, segment, print the result, write the plan.
//!
//! `cargo run --release -p handsync-segmenter --example segment_synthetic -- \
//!     [--demos N] [--rate HZ] [--trials N] [--iterations N] [--prior-dof X] [--write-demos DIR]
//!     [--plan FILE]`

use std::sync::atomic::AtomicBool;

use anyhow::Context;
use handsync_segmenter::{
    Demonstration, Progress, SEGMENT_NAMES, SegmentSettings, SyntheticGaiting, segment,
};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
    };
    let demos_n: u64 = arg("--demos").map_or(Ok(3), |v| v.parse())?;
    let mut settings = SegmentSettings::default();
    settings.observation.rate_hz = arg("--rate").map_or(Ok(50.0), |v| v.parse())?;
    settings.protocol.trials = arg("--trials").map_or(Ok(8), |v| v.parse())?;
    settings.sampler.iterations = arg("--iterations").map_or(Ok(400), |v| v.parse())?;
    settings.sampler.burn_in = settings.sampler.iterations / 2;
    if let Some(v) = arg("--prior-dof") {
        settings.sampler.emission_prior = handsync_segmenter::EmissionPrior::FromData {
            kappa0: 0.25,
            covariance_fraction: 0.5,
            dof_extra: v.parse()?,
        };
    }
    settings.protocol.progress_every = settings.sampler.iterations;

    let mut demos: Vec<Demonstration> = (0..demos_n)
        .map(|i| {
            SyntheticGaiting {
                seed: 100 + i,
                ..Default::default()
            }
            .generate(&format!("synthetic-gaiting-{i}"))
        })
        .collect();
    if let Some(dir) = arg("--write-demos") {
        let dir = std::path::Path::new(dir);
        for d in &demos {
            d.write(dir)?;
        }
        demos = Demonstration::load_dir(dir).context("reading the demonstrations back")?;
        println!(
            "wrote and re-read {} demonstrations in {}",
            demos.len(),
            dir.display()
        );
    }
    let t0 = std::time::Instant::now();
    let progress = |p: Progress| {
        if let Progress::TrialDone {
            trial,
            joint_log_likelihood,
            states_used,
            finished,
            of,
        } = p
        {
            eprintln!(
                "trial {trial} done ({finished}/{of}): joint log-lik {joint_log_likelihood:.1}, {states_used} states"
            );
        }
    };
    let out = segment(&demos, &settings, &progress, &AtomicBool::new(false))?;
    println!(
        "{} demonstrations at {} Hz, {} trials x {} sweeps in {:.1} s",
        demos.len(),
        settings.observation.rate_hz,
        settings.protocol.trials,
        settings.sampler.iterations,
        t0.elapsed().as_secs_f64()
    );
    println!(
        "states found: {} (states used incl. short-lived: {}); best trial {} (joint log-lik {:.1})",
        out.num_states, out.states_used, out.best_trial, out.log_likelihood
    );
    if let (Some(h), Some(hm)) = (out.hamming, out.hamming_merged) {
        println!(
            "Hamming error: {:.2} % raw, {:.2} % after merging short-lived states",
            100.0 * h,
            100.0 * hm
        );
    }
    for r in &out.roles {
        let seg = &out.plan.segments[r.segment];
        let label = r
            .matched_label
            .map_or("?", |l| SEGMENT_NAMES.get(l).copied().unwrap_or("?"));
        println!(
            "segment {} (state {}, true label: {label}): roles {:?}, mean sq. velocity [{}] (m/s)^2, {} runs of {:.2} s",
            r.segment,
            r.state,
            r.roles,
            seg.mean_squared_velocity
                .iter()
                .map(|v| format!("{v:.1e}"))
                .collect::<Vec<_>>()
                .join(", "),
            seg.runs,
            seg.mean_duration_s
        );
    }
    println!("segment order: {:?}", out.plan.order);
    if let Some(path) = arg("--plan") {
        out.plan.save_json(std::path::Path::new(path))?;
        println!("plan written to {path}");
    }
    Ok(())
}
