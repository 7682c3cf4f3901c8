//! `handsync-tactile eval`: a saved model's angle error on any recording (mean, sd, median, p90,
//! count, histogram PNG). The metrics and the binning are the library's ([`evaluate`]); this
//! only loads, prints and draws.

use std::path::PathBuf;

use anyhow::Context;
use handsync_tactile::dataset::{LoadOptions, load_csv};
use handsync_tactile::{Evaluation, SavedModel, evaluate, write_histogram_png};

/// Arguments of `eval`.
#[derive(Debug, Clone, clap::Args)]
pub struct EvalArgs {
    /// Model metadata JSON (models/tactile/NAME.json; the weights are found next to it).
    #[arg(long)]
    pub model: PathBuf,
    /// CSV of e1..e19,nx,ny,nz (or the raw quaternion form), the inputs as the model was
    /// trained on them (see the model's README).
    #[arg(long)]
    pub data: PathBuf,
    /// Write a histogram of the errors to this PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Skip bad CSV rows (they are listed) instead of failing.
    #[arg(long)]
    pub skip_bad_rows: bool,
}

/// Runs `eval` and prints its report to stdout.
pub fn run_eval(args: &EvalArgs) -> anyhow::Result<Evaluation> {
    let saved = SavedModel::load(&args.model)
        .with_context(|| format!("loading model {}", args.model.display()))?;
    let data = load_csv(
        &args.data,
        LoadOptions {
            skip_bad_rows: args.skip_bad_rows,
            ..Default::default()
        },
    )
    .with_context(|| format!("reading {}", args.data.display()))?;
    for bad in &data.skipped {
        eprintln!("skipped {bad}");
    }
    let inputs = saved.inputs(&data)?;
    let evaluation = evaluate(&saved.net, &inputs)
        .with_context(|| format!("evaluating on {}", args.data.display()))?;
    let m = &saved.metadata;
    println!(
        "model: {} ({}, trained on {}{})",
        args.model.display(),
        m.architecture,
        m.data_source,
        if m.synthetic_data { ", SYNTHETIC" } else { "" }
    );
    println!(
        "data: {} ({} samples, sha256 {})",
        data.source,
        data.len(),
        data.sha256
    );
    if let Some(episodes) = &m.retare {
        println!(
            "inputs: re-tared per contact episode as in training ({} episodes)",
            handsync_tactile::dataset::contact_episodes(&data.samples, episodes).len()
        );
    }
    if m.data_sha256 == data.sha256 {
        println!("note: this is the model's own training data (its error there is not a test)");
    }
    println!("angle error: {}", evaluation.summary);
    if let Some(png) = &args.png {
        let title = format!(
            "{}: angle error on {} ({} samples)",
            args.model
                .file_stem()
                .map_or_else(String::new, |s| s.to_string_lossy().into_owned()),
            args.data
                .file_name()
                .map_or_else(String::new, |s| s.to_string_lossy().into_owned()),
            data.len()
        );
        write_histogram_png(&evaluation.histogram, &evaluation.summary, &title, png)?;
        println!("histogram: {}", png.display());
    }
    Ok(evaluation)
}
