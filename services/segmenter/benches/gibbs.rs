//! Gibbs sweeps per second of the sticky HDP-HMM sampler (run: `cargo bench -p
//! handsync-segmenter`). Prints median and p99 sweep times for the reference shape
//! (5 sequences × 2,000 steps × 16 dims from a 3-state Gaussian HMM, L = 20, α = γ = 6,
//! κ = 50, fixed concentrations, NIW prior μ₀ = 0, κ₀ = 0.25, ν₀ = d + 2, Ψ₀ = I), the
//! Hamming error reached, scans over sequence length, dimension and L, each instruction set,
//! and an estimate of the paper's protocol (100 trials × 2,000 sweeps) on 2 threads.
//!
//! `HANDSYNC_BENCH_DATA=<dir>` also writes the reference data set (`data.csv`: sequence, t,
//! label, y0..y15) for the Python comparison in `bench/compare_hmmlearn.py`.
//! `HANDSYNC_BENCH_QUICK=1` shortens every measurement; `HANDSYNC_BENCH_REFERENCE_ONLY=1` stops
//! after the reference chains (for profiling); `HANDSYNC_BENCH_EMISSION_ONLY=1` runs only the
//! comparison of emission models (Gaussian vs AR(1), AR(2) sweeps at the same T, d, L).

#[path = "../examples/support/cpu_time.rs"]
mod cpu_time;

use std::io::Write;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use handsync_segmenter::{
    Concentrations, EmissionModel, EmissionPrior, GaussianHmm, Isa, NiwPrior, Observations,
    ProtocolSettings, SamplerSettings, StickyHdpHmm, SwitchingVar, hamming_error, run_protocol,
    trial_rng,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use cpu_time::{process_cpu_s, thread_cpu_ms};

struct Data {
    obs: Observations,
    labels: Vec<Vec<usize>>,
}

fn reference_data(sequences: usize, len: usize, dim: usize, seed: u64) -> Data {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let hmm = GaussianHmm::random(3, dim, 1.0, 0.99, &mut rng);
    let mut seqs = Vec::new();
    let mut labels = Vec::new();
    for _ in 0..sequences {
        let (y, z) = hmm.sample(len, &mut rng);
        seqs.push(y);
        labels.push(z);
    }
    Data {
        obs: Observations::new(dim, seqs).expect("finite synthetic data"),
        labels,
    }
}

fn settings(dim: usize, l: usize, iterations: usize) -> SamplerSettings {
    SamplerSettings {
        truncation: l,
        iterations,
        burn_in: iterations / 2,
        concentrations: Concentrations {
            alpha: 6.0,
            gamma: 6.0,
            kappa: 50.0,
            resample: None,
        },
        emission_prior: EmissionPrior::Explicit(NiwPrior::isotropic(
            dim,
            0.25,
            dim as f64 + 2.0,
            1.0,
        )),
        emission: Default::default(),
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i]
}

struct Timing {
    cpu_median_ms: f64,
    cpu_p99_ms: f64,
    median_ms: f64,
    p99_ms: f64,
    hamming: f64,
    states: usize,
}

/// Runs `iterations` sweeps, timing each; Hamming error of the best (joint log-likelihood)
/// sample in the second half.
fn time_chain(data: &Data, s: &SamplerSettings, isa: Isa, seed: u64) -> Timing {
    let mut sampler = StickyHdpHmm::with_isa(&data.obs, s, isa).expect("valid settings");
    sampler.start(trial_rng(seed, 0)).expect("start");
    let mut times = Vec::with_capacity(s.iterations);
    let mut cpu = Vec::with_capacity(s.iterations);
    let mut best = (f64::NEG_INFINITY, Vec::new(), 0);
    for it in 0..s.iterations {
        let t0 = Instant::now();
        let c0 = thread_cpu_ms();
        let st = sampler.step().expect("sweep");
        cpu.push(thread_cpu_ms() - c0);
        times.push(t0.elapsed().as_secs_f64() * 1e3);
        if it >= s.burn_in && st.joint_log_likelihood > best.0 {
            best = (
                st.joint_log_likelihood,
                sampler.states().to_vec(),
                st.states_used,
            );
        }
    }
    let off = sampler.offsets();
    let seqs: Vec<Vec<usize>> = (0..off.len() - 1)
        .map(|i| best.1[off[i]..off[i + 1]].to_vec())
        .collect();
    let hamming = hamming_error(&seqs, &data.labels).unwrap_or(f64::NAN);
    // Skip the first sweeps (page faults, cold caches) in the timing statistics.
    let mut steady: Vec<f64> = times[times.len().min(5)..].to_vec();
    if steady.is_empty() {
        steady = times;
    }
    steady.sort_by(f64::total_cmp);
    let mut cpu_steady: Vec<f64> = cpu[cpu.len().min(5)..].to_vec();
    if cpu_steady.is_empty() {
        cpu_steady = cpu;
    }
    cpu_steady.sort_by(f64::total_cmp);
    Timing {
        cpu_median_ms: percentile(&cpu_steady, 0.5),
        cpu_p99_ms: percentile(&cpu_steady, 0.99),
        median_ms: percentile(&steady, 0.5),
        p99_ms: percentile(&steady, 0.99),
        hamming,
        states: best.2,
    }
}

/// `sequences × len` steps of the switching VAR(1) "dance" (d = 2, 3 states of mean zero).
fn dance_data(sequences: usize, len: usize, seed: u64) -> Data {
    let truth = SwitchingVar::dance(0.5, 0.98);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut seqs, mut labels) = (Vec::new(), Vec::new());
    for _ in 0..sequences {
        let (y, z) = truth.sample(len, &mut rng);
        seqs.push(y);
        labels.push(z);
    }
    Data {
        obs: Observations::new(2, seqs).expect("finite synthetic data"),
        labels,
    }
}

/// Sweep time of each emission model on the same data, T, d and L: thread-CPU median and p99
/// over `sweeps` sweeps (the first 5 left out) of 3 seeds pooled, and the ratio to Gaussian.
fn emission_comparison(quick: bool, isa: Isa) {
    let sweeps = if quick { 20 } else { 200 };
    let seeds = if quick { 1 } else { 3 };
    println!(
        "\n== emission models at the same size: thread-CPU ms per sweep, median / p99 over {seeds} seeds x {sweeps} sweeps =="
    );
    let shapes = [
        (
            "switching VAR(1) dance, 5 x 2000, d = 2, L = 20",
            dance_data(5, 2000, 31),
            2,
        ),
        (
            "Gaussian-HMM reference, 5 x 2000, d = 16, L = 20",
            reference_data(5, 2000, 16, 7),
            16,
        ),
    ];
    for (name, data, d) in &shapes {
        println!("{name}:");
        let mut gaussian_median = f64::NAN;
        for emission in [
            EmissionModel::Gaussian,
            EmissionModel::Autoregressive { order: 1 },
            EmissionModel::Autoregressive { order: 2 },
        ] {
            let mut s = settings(*d, 20, sweeps);
            s.emission = emission;
            let (mut medians, mut p99s) = (Vec::new(), Vec::new());
            let mut hamming = Vec::new();
            for seed in 0..seeds {
                let t = time_chain(data, &s, isa, seed);
                medians.push(t.cpu_median_ms);
                p99s.push(t.cpu_p99_ms);
                hamming.push(100.0 * t.hamming);
            }
            let mut sorted = medians.clone();
            sorted.sort_by(f64::total_cmp);
            let median = percentile(&sorted, 0.5);
            if emission == EmissionModel::Gaussian {
                gaussian_median = median;
            }
            let fmt = |v: &[f64]| {
                v.iter()
                    .map(|x| format!("{x:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            println!(
                "  {:>8}: median {median:.3} ms (per seed {}), p99 {}; {:.2} x Gaussian; Hamming error {} %",
                emission.to_string(),
                fmt(&medians),
                fmt(&p99s),
                median / gaussian_median,
                fmt(&hamming)
            );
        }
    }
}

fn main() {
    // `cargo bench` passes `--bench`; ignore arguments.
    let quick = std::env::var("HANDSYNC_BENCH_QUICK").is_ok();
    let isa = Isa::detect();
    println!("instruction set: {isa:?}");
    if std::env::var("HANDSYNC_BENCH_EMISSION_ONLY").is_ok() {
        emission_comparison(quick, isa);
        return;
    }

    let reference = reference_data(5, 2000, 16, 7);
    if let Ok(dir) = std::env::var("HANDSYNC_BENCH_DATA") {
        let path = std::path::Path::new(&dir).join("data.csv");
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path).expect("create data.csv"));
        let d = reference.obs.dim();
        let header: Vec<String> = (0..d).map(|i| format!("y{i}")).collect();
        writeln!(f, "sequence,t,label,{}", header.join(",")).expect("write");
        for s in 0..reference.obs.num_sequences() {
            for (t, row) in reference.obs.sequence(s).chunks_exact(d).enumerate() {
                let vals: Vec<String> = row.iter().map(|v| format!("{v:.17e}")).collect();
                writeln!(f, "{s},{t},{},{}", reference.labels[s][t], vals.join(","))
                    .expect("write");
            }
        }
        println!("wrote {}", path.display());
    }

    let iters = if quick { 60 } else { 400 };
    println!(
        "\n== reference: 5 x 2000 steps, d = 16, 3-state HMM, L = 20, alpha = gamma = 6, kappa = 50 =="
    );
    for seed in 0..if quick { 1 } else { 3 } {
        let t = time_chain(&reference, &settings(16, 20, iters), isa, seed);
        println!(
            "seed {seed}: {iters} sweeps, thread-CPU median {:.3} ms/sweep (p99 {:.3}); wall median {:.3} ms, p99 {:.3} ms, {:.0} sweeps/s (wall); states {}, Hamming error {:.4} %",
            t.cpu_median_ms,
            t.cpu_p99_ms,
            t.median_ms,
            t.p99_ms,
            1e3 / t.median_ms,
            t.states,
            100.0 * t.hamming
        );
    }

    if !quick {
        // The paper's chain length: 2,000 sweeps, best sample of the second half.
        let t = time_chain(&reference, &settings(16, 20, 2000), isa, 0);
        println!(
            "seed 0: 2000 sweeps, thread-CPU median {:.3} ms/sweep (p99 {:.3}); states {}, Hamming error {:.4} %",
            t.cpu_median_ms,
            t.cpu_p99_ms,
            t.states,
            100.0 * t.hamming
        );
    }
    if std::env::var("HANDSYNC_BENCH_REFERENCE_ONLY").is_ok() {
        return;
    }

    emission_comparison(quick, isa);

    println!("\n== instruction sets (reference shape, 40 sweeps, same seed) ==");
    let mut fingerprints = Vec::new();
    for candidate in [Isa::Portable, Isa::Avx2Fma, Isa::Avx512] {
        if !candidate.supported() {
            println!("{candidate:?}: not supported here");
            continue;
        }
        let s = settings(16, 20, 40);
        let mut sampler = StickyHdpHmm::with_isa(&reference.obs, &s, candidate).expect("valid");
        sampler.start(trial_rng(3, 0)).expect("start");
        let mut times = Vec::new();
        let mut last = 0.0;
        for _ in 0..s.iterations {
            let t0 = Instant::now();
            last = sampler.step().expect("sweep").joint_log_likelihood;
            times.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        fingerprints.push((last.to_bits(), sampler.states().to_vec()));
        println!(
            "{candidate:?}: median {:.3} ms/sweep; joint log-lik after 40 sweeps {last:.6}",
            percentile(&times, 0.5)
        );
    }
    let identical = fingerprints.windows(2).all(|w| w[0] == w[1]);
    println!("bit-identical chains across instruction sets: {identical}");

    let short = if quick { 15 } else { 60 };
    println!("\n== sweep time vs total length T (d = 16, L = 20) ==");
    for (seqs, len) in [(1, 500), (1, 2000), (5, 2000), (20, 2000)] {
        let data = reference_data(seqs, len, 16, 11);
        let t = time_chain(&data, &settings(16, 20, short), isa, 1);
        println!(
            "{seqs:>2} x {len}: CPU median {:.3} ms, p99 {:.3} ms; wall median {:.3} ms ({:.0} sweeps/s)",
            t.cpu_median_ms,
            t.cpu_p99_ms,
            t.median_ms,
            1e3 / t.median_ms
        );
    }
    println!("\n== sweep time vs dimension d (5 x 2000, L = 20) ==");
    for d in [2, 4, 8, 16, 32] {
        let data = reference_data(5, 2000, d, 12);
        let t = time_chain(&data, &settings(d, 20, short), isa, 1);
        println!(
            "d = {d:>2}: CPU median {:.3} ms, p99 {:.3} ms; wall median {:.3} ms ({:.0} sweeps/s)",
            t.cpu_median_ms,
            t.cpu_p99_ms,
            t.median_ms,
            1e3 / t.median_ms
        );
    }
    println!("\n== sweep time vs truncation L (5 x 2000, d = 16) ==");
    for l in [5, 10, 20, 40] {
        let t = time_chain(&reference, &settings(16, l, short), isa, 1);
        println!(
            "L = {l:>2}: CPU median {:.3} ms, p99 {:.3} ms; wall median {:.3} ms ({:.0} sweeps/s)",
            t.cpu_median_ms,
            t.cpu_p99_ms,
            t.median_ms,
            1e3 / t.median_ms
        );
    }
    {
        let mut s = settings(16, 20, short);
        s.concentrations.resample = Some(Default::default());
        let t = time_chain(&reference, &s, isa, 1);
        println!(
            "\nreference shape with concentrations resampled: CPU median {:.3} ms, p99 {:.3} ms; wall median {:.3} ms",
            t.cpu_median_ms, t.cpu_p99_ms, t.median_ms
        );
    }

    println!("\n== protocol estimate: 100 trials x 2000 sweeps on 2 threads (reference shape) ==");
    let (trials, sweeps) = if quick { (2, 20) } else { (4, 200) };
    let s = settings(16, 20, sweeps);
    let protocol = ProtocolSettings {
        trials,
        seed: 5,
        threads: 2,
        progress_every: 1000,
    };
    let t0 = Instant::now();
    let c0 = process_cpu_s();
    let out = run_protocol(
        &reference.obs,
        &s,
        &protocol,
        &|_| {},
        &AtomicBool::new(false),
    )
    .expect("protocol");
    let secs = t0.elapsed().as_secs_f64();
    let cpu = process_cpu_s() - c0;
    let per_sweep = secs / (trials as f64 * sweeps as f64);
    let cpu_per_sweep = cpu / (trials as f64 * sweeps as f64);
    println!(
        "{trials} trials x {sweeps} sweeps on 2 threads: {secs:.2} s ({:.3} ms per trial-sweep per pool); best trial {} joint log-lik {:.1}",
        per_sweep * 1e3,
        out.best.trial,
        out.best.joint_log_likelihood
    );
    println!(
        "CPU time {cpu:.2} s ({:.2} of 2 cores busy with this job; {:.3} ms CPU per trial-sweep)",
        cpu / secs,
        cpu_per_sweep * 1e3
    );
    println!(
        "estimate for 100 x 2000 on 2 threads: {:.1} min at the measured wall rate; {:.1} min if both cores were ours alone (CPU time / 2)",
        per_sweep * 100.0 * 2000.0 / 60.0,
        cpu_per_sweep * 100.0 * 2000.0 / 2.0 / 60.0
    );
}
