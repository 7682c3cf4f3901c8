//! Switching-AR benchmark (issue 19 part 3): sequences sampled from a known 3-state switching
//! VAR(1) whose states all have mean zero and differ only in their dynamics
//! ([`SwitchingVar::dance`], after the honeybee benchmark of Fox et al.), segmented by the
//! sticky HDP-HMM with Gaussian emissions and with AR(1) and AR(2) emissions (the sticky
//! HDP-AR-HMM), and — when `HANDSYNC_PYTHON` names a Python with hmmlearn — by hmmlearn's
//! GaussianHMM given the true K = 3 (`bench/hmmlearn_switching_ar.py`), on the same data.
//! Prints a Markdown table: states, Hamming error (mean ± sd over the seeds), time.
//!
//! ```text
//! HANDSYNC_PYTHON=/tmp/hmml/bin/python cargo run --release -p handsync-segmenter \
//!     --no-default-features --example switching_ar -- [--seeds 3] [--sequences 4] [--len 400]
//!     [--trials 4] [--iterations 400] [--truncation 10] [--noise 0.5] [--stay 0.98] [--out DIR]
//! ```
//!
//! The data of seed s (standardised as the service standardises ψ) is written to
//! `DIR/switching-ar-seed-<s>.csv` (`sequence,t,label,y0,y1`; default DIR: the system's
//! temporary folder), which is what the Python script reads.

use std::io::Write;
use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

#[path = "support/cpu_time.rs"]
mod cpu_time;

use anyhow::{Context, bail};
use cpu_time::process_cpu_s;
use handsync_segmenter::{
    EmissionModel, Observations, ProtocolSettings, SamplerSettings, SwitchingVar, hamming_error,
    merge_minor_states, run_protocol,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// One model's results over the seeds.
#[derive(Default)]
struct Row {
    name: String,
    /// Distinct states in the best sample.
    used: Vec<usize>,
    /// States covering ≥ 1 % of the steps.
    found: Vec<usize>,
    hamming: Vec<f64>,
    /// CPU ms per sweep (Rust) or CPU s per fit (hmmlearn).
    time: Vec<f64>,
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

/// One line of the table: `row`'s name with `suffix`, its states, Hamming error and mean time.
fn print_row(row: &Row, suffix: &str, time: impl Fn(f64) -> String) {
    let (m, s) = mean_sd(&row.hamming);
    let (t, _) = mean_sd(&row.time);
    println!(
        "| {}{suffix} | {} | {} | {:.2} ± {:.2} % | {} |",
        row.name,
        list(&row.used),
        list(&row.found),
        100.0 * m,
        100.0 * s,
        time(t)
    );
}

fn list(v: &[usize]) -> String {
    v.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

fn write_csv(path: &PathBuf, obs: &Observations, labels: &[Vec<usize>]) -> anyhow::Result<()> {
    let mut f = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?,
    );
    let d = obs.dim();
    let header: Vec<String> = (0..d).map(|i| format!("y{i}")).collect();
    writeln!(f, "sequence,t,label,{}", header.join(","))?;
    for (s, truth) in labels.iter().enumerate() {
        for (t, row) in obs.sequence(s).chunks_exact(d).enumerate() {
            let vals: Vec<String> = row.iter().map(|v| format!("{v:.17e}")).collect();
            writeln!(f, "{s},{t},{},{}", truth[t], vals.join(","))?;
        }
    }
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
    };
    let seeds: u64 = arg("--seeds").map_or(Ok(3), |v| v.parse())?;
    let sequences: usize = arg("--sequences").map_or(Ok(4), |v| v.parse())?;
    let len: usize = arg("--len").map_or(Ok(400), |v| v.parse())?;
    let trials: u32 = arg("--trials").map_or(Ok(4), |v| v.parse())?;
    let iterations: usize = arg("--iterations").map_or(Ok(400), |v| v.parse())?;
    let truncation: usize = arg("--truncation").map_or(Ok(10), |v| v.parse())?;
    let noise: f64 = arg("--noise").map_or(Ok(0.5), |v| v.parse())?;
    let stay: f64 = arg("--stay").map_or(Ok(0.98), |v| v.parse())?;
    let out = arg("--out").map_or_else(std::env::temp_dir, PathBuf::from);
    std::fs::create_dir_all(&out)?;
    let python = std::env::var("HANDSYNC_PYTHON").ok();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("bench/hmmlearn_switching_ar.py");

    let truth = SwitchingVar::dance(noise, stay);
    let models = [
        EmissionModel::Gaussian,
        EmissionModel::Autoregressive { order: 1 },
        EmissionModel::Autoregressive { order: 2 },
    ];
    let mut rows: Vec<Row> = models
        .iter()
        .map(|m| Row {
            name: format!("sticky HDP-HMM, `--emission {m}`"),
            ..Row::default()
        })
        .collect();
    let mut baseline = Row {
        name: format!("hmmlearn GaussianHMM, true K = {}", truth.num_states()),
        ..Row::default()
    };
    let mut hmmlearn_version = String::new();
    for seed in 0..seeds {
        let mut rng = ChaCha8Rng::seed_from_u64(1000 + seed);
        let (mut seqs, mut labels) = (Vec::new(), Vec::new());
        for _ in 0..sequences {
            let (y, z) = truth.sample(len, &mut rng);
            seqs.push(y);
            labels.push(z);
        }
        let obs = Observations::new(truth.dim, seqs)?.standardized();
        let csv = out.join(format!("switching-ar-seed-{seed}.csv"));
        write_csv(&csv, &obs, &labels)?;
        for (row, &emission) in rows.iter_mut().zip(&models) {
            let settings = SamplerSettings {
                truncation,
                iterations,
                burn_in: iterations / 2,
                emission,
                ..SamplerSettings::default()
            };
            let protocol = ProtocolSettings {
                trials,
                seed,
                threads: 0,
                progress_every: iterations,
            };
            let (t0, c0) = (Instant::now(), process_cpu_s());
            let o = run_protocol(&obs, &settings, &protocol, &|_| {}, &AtomicBool::new(false))?;
            let cpu = process_cpu_s() - c0;
            let h = hamming_error(&o.best.state_sequences, &labels).context("Hamming error")?;
            let (_, kept) = merge_minor_states(&o.best.state_sequences, 0.01);
            eprintln!(
                "seed {seed}, {emission}: {} states used ({} ≥ 1 %), Hamming error {:.2} %, {:.1} s wall, {:.3} ms CPU per sweep",
                o.best.states_used,
                kept.len(),
                100.0 * h,
                t0.elapsed().as_secs_f64(),
                1e3 * cpu / (trials as f64 * iterations as f64)
            );
            row.used.push(o.best.states_used);
            row.found.push(kept.len());
            row.hamming.push(h);
            row.time
                .push(1e3 * cpu / (trials as f64 * iterations as f64));
        }
        if let Some(py) = &python {
            let k = truth.num_states().to_string();
            // Single-threaded BLAS: the fit is tiny, and threads only contend for the cores.
            let output = Command::new(py)
                .env("OMP_NUM_THREADS", "1")
                .env("OPENBLAS_NUM_THREADS", "1")
                .env("MKL_NUM_THREADS", "1")
                .arg(&script)
                .arg(&csv)
                .arg(&k)
                .output()
                .with_context(|| format!("running {py}"))?;
            if !output.status.success() {
                bail!(
                    "{} failed: {}",
                    script.display(),
                    String::from_utf8_lossy(&output.stderr)
                );
            }
            let line = String::from_utf8_lossy(&output.stdout);
            let v: serde_json::Value = serde_json::from_str(line.trim())
                .with_context(|| format!("parsing the script's output `{line}`"))?;
            let h = v["hamming"].as_f64().context("hamming")?;
            let states = v["states"].as_u64().context("states")? as usize;
            let fit = v["fit_s"].as_f64().context("fit_s")?;
            let cpu = v["cpu_s"].as_f64().context("cpu_s")?;
            hmmlearn_version = v["hmmlearn"].as_str().unwrap_or("?").to_string();
            eprintln!(
                "seed {seed}, hmmlearn: {states} states, Hamming error {:.2} %, {fit:.2} s wall, {cpu:.2} s CPU",
                100.0 * h
            );
            baseline.used.push(states);
            baseline.found.push(states);
            baseline.hamming.push(h);
            baseline.time.push(cpu);
        }
    }

    println!(
        "\n{sequences} sequences x {len} steps, d = 2, 3-state switching VAR(1) `SwitchingVar::dance({noise}, {stay})`, seeds 0..{seeds}; sticky HDP-HMM: L = {truncation}, {trials} trials x {iterations} sweeps, best sample of the second half, concentrations resampled\n"
    );
    println!(
        "| model | states used (per seed) | states ≥ 1 % of steps | Hamming error, mean ± sd | time |"
    );
    println!("|---|---|---|---|---|");
    for row in &rows {
        print_row(row, "", |t| format!("{t:.3} ms CPU per sweep"));
    }
    if python.is_some() {
        print_row(
            &baseline,
            &format!(" (hmmlearn {hmmlearn_version}, best of 5 EM restarts)"),
            |t| format!("{t:.2} s CPU per fit (5 restarts + Viterbi)"),
        );
    } else {
        println!("\n(hmmlearn skipped: set HANDSYNC_PYTHON to a Python with hmmlearn)");
    }
    Ok(())
}
