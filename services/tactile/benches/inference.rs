//! Inference latency of f_NN: one finger (batch 1) and all four in one batch (batch 4), with the
//! tch nn module and with the TorchScript module (tch::CModule), on the SAME weights (the
//! committed fixture tests/fixtures/contact_normal_2x200.pt, 2 × 200), next to PyTorch in Python
//! on those weights, measured in the same run when a full-PyTorch Python exists
//! ($HANDSYNC_TORCH_PYTHON, else /tmp/venv-torch/bin/python). Prints p50/p99 after criterion.
//! libtorch intra-op threads: 1 (set here and in the Python script) for comparable numbers.
//!
//! Also the ensembles of issue 19 (K = 3, 5 members of 2 × 200, stacked weights, one batched
//! product per layer) and the shipped model `models/tactile/biotac_trial1.json` as saved, at
//! batch 4 (the four fingers): the target is p50 ≤ 30 µs. With it, in the summary, the same
//! network called on a tensor (the path before `predict_into` transformed and checked each
//! reading on the CPU) and a 2 × 200 network with the l2-log-norm input transform, to show what
//! the per-reading transform costs.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use criterion::{Criterion, criterion_group};
use handsync_tactile::{
    Architecture, ContactNormalNet, InputNormalization, InputTransform, NormalModel, SavedModel,
    TactileError, TorchScriptModel,
};

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/contact_normal_2x200.pt")
}

fn models() -> (ContactNormalNet, TorchScriptModel) {
    let ts = TorchScriptModel::load(&fixture()).expect("fixture loads");
    let mut net = ContactNormalNet::new(Architecture::PAPER, &InputNormalization::identity())
        .expect("network");
    net.copy_from_named(&ts.named_parameters().expect("parameters"))
        .expect("same shapes");
    (net, ts)
}

/// A 2 × 200 ensemble of `members` (initial weights: the timing does not depend on them).
fn ensemble(members: usize) -> ContactNormalNet {
    ContactNormalNet::new(
        Architecture {
            members,
            ..Architecture::PAPER
        },
        &InputNormalization::identity(),
    )
    .expect("ensemble")
}

fn shipped() -> Option<SavedModel> {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/tactile/biotac_trial1.json");
    SavedModel::load(&path).ok()
}

/// `predict_into` as it was before the input transform: the readings straight into a tensor,
/// `forward` on it, the output copied out.
struct TensorPath<'a>(&'a ContactNormalNet);

impl NormalModel for TensorPath<'_> {
    fn predict_into(&self, x: &[[f32; 19]], out: &mut [[f32; 3]]) -> Result<(), TactileError> {
        let xs = tch::Tensor::from_slice(x.as_flattened()).view([x.len() as i64, 19]);
        let y = tch::no_grad(|| self.0.forward(&xs)).contiguous();
        let n = out.len() * 3;
        y.f_copy_data(out.as_flattened_mut(), n)?;
        if out.as_flattened().iter().any(|v| !v.is_finite()) {
            return Err(TactileError::Invalid("not finite".into()));
        }
        Ok(())
    }
}

/// A 2 × 200 network on the l2-log-norm transform (20 inputs; identity standardisation).
fn l2_log_norm() -> ContactNormalNet {
    let t = InputTransform::L2LogNorm;
    let norm = InputNormalization {
        transform: t,
        mean: vec![0.0; t.features()],
        std: vec![1.0; t.features()],
    };
    ContactNormalNet::new(Architecture::PAPER, &norm).expect("network")
}

fn inputs(batch: usize) -> Vec<[f32; 19]> {
    (0..batch)
        .map(|b| std::array::from_fn(|i| ((i * 7 + b * 13) % 17) as f32 - 8.0))
        .collect()
}

fn bench(c: &mut Criterion) {
    tch::set_num_threads(1);
    let (net, ts) = models();
    let mut group = c.benchmark_group("contact_normal_forward");
    for batch in [1usize, 4] {
        let x = inputs(batch);
        let mut out = vec![[0f32; 3]; batch];
        group.bench_function(format!("tch nn, batch {batch}"), |b| {
            b.iter(|| net.predict_into(black_box(&x), &mut out).unwrap())
        });
        group.bench_function(format!("tch CModule, batch {batch}"), |b| {
            b.iter(|| ts.predict_into(black_box(&x), &mut out).unwrap())
        });
    }
    let x = inputs(4);
    let mut out = vec![[0f32; 3]; 4];
    for k in [3usize, 5] {
        let e = ensemble(k);
        group.bench_function(format!("tch ensemble of {k}, batch 4"), |b| {
            b.iter(|| e.predict_into(black_box(&x), &mut out).unwrap())
        });
    }
    if let Some(m) = shipped() {
        group.bench_function(
            format!("biotac_trial1 ({}), batch 4", m.metadata.architecture),
            |b| b.iter(|| m.net.predict_into(black_box(&x), &mut out).unwrap()),
        );
    }
    group.finish();
}

/// CPU time of the calling thread (µs): unlike the wall clock, it does not count the time the
/// thread was preempted, so on a busy shared machine it stays close to the idle latency.
fn thread_cpu_us() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the valid pointer given.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e6 + ts.tv_nsec as f64 / 1e3
}

/// Wall-clock p50 and p99, and thread-CPU-time p50 (µs) of `iters` calls.
fn percentiles(model: &dyn NormalModel, batch: usize, iters: usize) -> (f64, f64, f64) {
    let x = inputs(batch);
    let mut out = vec![[0f32; 3]; batch];
    for _ in 0..500 {
        model.predict_into(&x, &mut out).unwrap();
    }
    let mut wall = Vec::with_capacity(iters);
    let mut cpu = Vec::with_capacity(iters);
    for _ in 0..iters {
        let (t0, c0) = (Instant::now(), thread_cpu_us());
        model.predict_into(black_box(&x), &mut out).unwrap();
        cpu.push(thread_cpu_us() - c0);
        wall.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    wall.sort_by(f64::total_cmp);
    cpu.sort_by(f64::total_cmp);
    (
        wall[iters / 2],
        wall[(iters * 99 / 100).min(iters - 1)],
        cpu[iters / 2],
    )
}

fn python() -> Option<PathBuf> {
    let p = std::env::var_os("HANDSYNC_TORCH_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/tmp/venv-torch/bin/python"));
    p.is_file().then_some(p)
}

fn summary() {
    tch::set_num_threads(1);
    let (net, ts) = models();
    let iters = 5000;
    println!(
        "\ncontact-normal forward latency, 2×200, libtorch 1 thread, {iters} iterations (µs):"
    );
    println!("(cpu p50: the thread's CPU time per call, preemption on a busy machine left out)");
    println!(
        "{:<42} {:>5} {:>9} {:>9} {:>9}",
        "implementation", "batch", "p50", "p99", "cpu p50"
    );
    let row = |name: &str, batch: usize, (p50, p99, cpu): (f64, f64, f64)| {
        println!("{name:<42} {batch:>5} {p50:>9.1} {p99:>9.1} {cpu:>9.1}");
    };
    for batch in [1usize, 4] {
        row("tch nn (Rust)", batch, percentiles(&net, batch, iters));
        row("tch CModule (Rust)", batch, percentiles(&ts, batch, iters));
    }
    for k in [3usize, 5] {
        row(
            &format!("tch ensemble of {k} (Rust)"),
            4,
            percentiles(&ensemble(k), 4, iters),
        );
    }
    match shipped() {
        Some(m) => {
            row(
                &format!("biotac_trial1 {} (Rust)", m.metadata.architecture),
                4,
                percentiles(&m.net, 4, iters),
            );
            row(
                "biotac_trial1, tensor path (Rust)",
                4,
                percentiles(&TensorPath(&m.net), 4, iters),
            );
        }
        None => println!("(models/tactile/biotac_trial1.json did not load)"),
    }
    row(
        "2×200, l2-log-norm input (Rust)",
        4,
        percentiles(&l2_log_norm(), 4, iters),
    );
    let Some(py) = python() else {
        println!("(no full-PyTorch Python: set HANDSYNC_TORCH_PYTHON to time PyTorch eager)");
        return;
    };
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scripts/bench_pytorch.py");
    match std::process::Command::new(&py)
        .arg(&script)
        .arg(fixture())
        .arg(iters.to_string())
        .arg("1")
        .output()
    {
        Ok(o) if o.status.success() => {
            for line in String::from_utf8_lossy(&o.stdout).lines() {
                let Ok(v) = serde_json::from_str::<serde_json::Value>(line) else {
                    continue;
                };
                println!(
                    "{:<42} {:>5} {:>9.1} {:>9.1}",
                    format!("{} (Python)", v["name"].as_str().unwrap_or("?")),
                    v["batch"].as_u64().unwrap_or(0),
                    v["p50_us"].as_f64().unwrap_or(f64::NAN),
                    v["p99_us"].as_f64().unwrap_or(f64::NAN)
                );
            }
        }
        Ok(o) => println!(
            "PyTorch timing failed: {}",
            String::from_utf8_lossy(&o.stderr)
        ),
        Err(e) => println!("PyTorch timing failed: {e}"),
    }
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    summary();
}
