//! Fig. 4 reproduced kinematically: three fingertips coupled by Eq. 9–10 (Algorithm 1 steps
//! 2–6 with clamping), integrated with the ideal fingertip kinematics ẋᵢ = ẋᵢ^d at 1 kHz.
//!
//! 1,000 cases with random initial positions and random z^d (fixed attractor pairs); per time
//! sample, SSE of (z^c − z^d) and Σᵢ(αᵢ − z^c)²: median and 25–75 % band across cases; plus
//! one example where all fingers start at the same point (Fig. 4 left / top right).
//!
//! Usage: `cargo run --release -p handsync-controller --example fig4_coupled_ds -- [OUT_DIR]
//! [--cases N] [--seed S]` (default OUT_DIR `out/fig4/`). Writes `fig4_sse.csv`,
//! `fig4_example.csv`, `fig4_sse.png`, `fig4_example.png`; prints how many cases converged.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use handsync_controller::{AttractorPair, Coordination, CoupledDs, TaskVector};
use plotters::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 3;
const DT: f64 = 1e-3;
const SECONDS: f64 = 12.0;
const SAMPLE_EVERY: usize = 10; // 100 Hz samples
/// A case counts as converged when every |αᵢ − z^d| and |z^c − z^d| is below this at the end.
const CONVERGED_TOL: f64 = 1e-3;
/// SSE values are floored here for the log plot.
const FLOOR: f64 = 1e-12;

struct Args {
    out: PathBuf,
    cases: usize,
    seed: u64,
}

fn parse_args() -> Result<Args> {
    let mut args = Args {
        out: PathBuf::from("out/fig4"),
        cases: 1000,
        seed: 4,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--cases" => args.cases = it.next().context("--cases N")?.parse()?,
            "--seed" => args.seed = it.next().context("--seed S")?.parse()?,
            s if s.starts_with("--") => bail!("unknown option {s}"),
            s => args.out = PathBuf::from(s),
        }
    }
    if args.cases == 0 {
        bail!("--cases must be > 0");
    }
    Ok(args)
}

fn pairs() -> Result<[AttractorPair; N]> {
    // Three fingertips closing on an object (metres): x⁽¹⁾ open, x⁽²⁾ on the object.
    Ok([
        AttractorPair::new(
            TaskVector::new(0.00, -0.04, 0.10),
            TaskVector::new(0.02, -0.02, 0.03),
        )?,
        AttractorPair::new(
            TaskVector::new(0.00, 0.00, 0.10),
            TaskVector::new(0.03, 0.00, 0.04),
        )?,
        AttractorPair::new(
            TaskVector::new(0.00, 0.04, 0.10),
            TaskVector::new(0.02, 0.02, 0.03),
        )?,
    ])
}

struct Trace {
    t: Vec<f64>,
    sse_zc: Vec<f64>,
    sse_alpha: Vec<f64>,
    z_c: Vec<f64>,
    alpha: Vec<[f64; N]>,
}

fn simulate(pairs: &[AttractorPair; N], x0: [TaskVector; N], z_d: f64) -> (Trace, bool) {
    let ds = CoupledDs::<N>::default();
    let mut out = Coordination::<N>::default();
    let mut x = x0;
    let steps = (SECONDS / DT) as usize;
    let mut tr = Trace {
        t: Vec::new(),
        sse_zc: Vec::new(),
        sse_alpha: Vec::new(),
        z_c: Vec::new(),
        alpha: Vec::new(),
    };
    for k in 0..=steps {
        ds.step(pairs, z_d, &x, DT, &mut out);
        if k % SAMPLE_EVERY == 0 {
            tr.t.push(k as f64 * DT);
            tr.sse_zc.push((out.z_coupling - z_d).powi(2));
            tr.sse_alpha.push(
                out.fingers
                    .iter()
                    .map(|f| (f.alpha - out.z_coupling).powi(2))
                    .sum(),
            );
            tr.z_c.push(out.z_coupling);
            tr.alpha.push(std::array::from_fn(|i| out.fingers[i].alpha));
        }
        for (xi, f) in x.iter_mut().zip(&out.fingers) {
            *xi += f.x_dot_desired * DT;
        }
    }
    let converged = (out.z_coupling - z_d).abs() < CONVERGED_TOL
        && out
            .fingers
            .iter()
            .all(|f| (f.alpha - z_d).abs() < CONVERGED_TOL);
    (tr, converged)
}

fn quantile(sorted: &[f64], p: f64) -> f64 {
    let pos = (sorted.len() - 1) as f64 * p;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// Per time sample: (q25, median, q75).
fn bands(series: &[Vec<f64>]) -> Vec<(f64, f64, f64)> {
    let n_t = series[0].len();
    let mut col = vec![0.0; series.len()];
    (0..n_t)
        .map(|k| {
            for (c, s) in col.iter_mut().zip(series) {
                *c = s[k];
            }
            col.sort_by(|a, b| a.total_cmp(b));
            (
                quantile(&col, 0.25),
                quantile(&col, 0.5),
                quantile(&col, 0.75),
            )
        })
        .collect()
}

fn plot_sse(
    path: &PathBuf,
    t: &[f64],
    zc: &[(f64, f64, f64)],
    al: &[(f64, f64, f64)],
    cases: usize,
) -> Result<()> {
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Fig. 4: SSE over {cases} random cases (median, 25–75 %)"),
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..SECONDS, (FLOOR..10.0).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc("SSE")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()?;
    let series = [
        (zc, RGBColor(200, 40, 40), "(z^c − z^d)²"),
        (al, RGBColor(30, 90, 200), "Σ(α_i − z^c)²"),
    ];
    for (b, color, label) in series {
        let f = |v: f64| v.max(FLOOR);
        let mut poly: Vec<(f64, f64)> = t.iter().zip(b).map(|(&x, q)| (x, f(q.2))).collect();
        poly.extend(t.iter().zip(b).rev().map(|(&x, q)| (x, f(q.0))));
        chart.draw_series(std::iter::once(Polygon::new(
            poly,
            color.mix(0.25).filled(),
        )))?;
        chart
            .draw_series(LineSeries::new(
                t.iter().zip(b).map(|(&x, q)| (x, f(q.1))),
                color.stroke_width(2),
            ))?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn plot_example(path: &PathBuf, tr: &Trace, z_d: f64) -> Result<()> {
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Fig. 4 example: same start, z^d = {z_d:.2}"),
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..SECONDS, -0.1..1.3)?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc("relative distance")
        .draw()?;
    let colors = [
        RGBColor(200, 40, 40),
        RGBColor(30, 150, 60),
        RGBColor(30, 90, 200),
    ];
    for (i, c) in colors.iter().enumerate() {
        let c = *c;
        chart
            .draw_series(LineSeries::new(
                tr.t.iter().zip(&tr.alpha).map(|(&t, a)| (t, a[i])),
                c.stroke_width(2),
            ))?
            .label(format!("α_{}", i + 1))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .draw_series(LineSeries::new(
            tr.t.iter().zip(&tr.z_c).map(|(&t, z)| (t, *z)),
            BLACK.stroke_width(1),
        ))?
        .label("z^c")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    chart
        .draw_series(LineSeries::new(
            [(0.0, z_d), (SECONDS, z_d)],
            BLACK.mix(0.4),
        ))?
        .label("z^d")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn main() -> Result<()> {
    let args = parse_args()?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let pairs = pairs()?;
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut sse_zc = Vec::with_capacity(args.cases);
    let mut sse_alpha = Vec::with_capacity(args.cases);
    let mut converged = 0usize;
    let mut t = Vec::new();
    for _ in 0..args.cases {
        // Random starts in a 10 cm box around the task, random z^d ∈ [0, 1].
        let x0: [TaskVector; N] = std::array::from_fn(|_| {
            TaskVector::new(
                rng.random_range(-0.03..0.07),
                rng.random_range(-0.06..0.06),
                rng.random_range(0.0..0.12),
            )
        });
        let z_d: f64 = rng.random_range(0.0..1.0);
        let (tr, ok) = simulate(&pairs, x0, z_d);
        converged += ok as usize;
        t = tr.t;
        sse_zc.push(tr.sse_zc);
        sse_alpha.push(tr.sse_alpha);
    }
    let bz = bands(&sse_zc);
    let ba = bands(&sse_alpha);

    let csv_path = args.out.join("fig4_sse.csv");
    let mut w = csv::Writer::from_path(&csv_path)?;
    w.write_record([
        "t_s",
        "sse_zc_zd_q25",
        "sse_zc_zd_median",
        "sse_zc_zd_q75",
        "sse_alpha_zc_q25",
        "sse_alpha_zc_median",
        "sse_alpha_zc_q75",
    ])?;
    for k in 0..t.len() {
        w.write_record(
            [t[k], bz[k].0, bz[k].1, bz[k].2, ba[k].0, ba[k].1, ba[k].2]
                .map(|v| format!("{v:.6e}")),
        )?;
    }
    w.flush()?;

    // Example: all fingertips start at the same point (Fig. 4 left).
    let z_d_example = 0.3;
    let start = TaskVector::new(0.0, 0.0, 0.11);
    let (ex, ex_ok) = simulate(&pairs, [start; N], z_d_example);
    let ex_path = args.out.join("fig4_example.csv");
    let mut w = csv::Writer::from_path(&ex_path)?;
    w.write_record(["t_s", "alpha_1", "alpha_2", "alpha_3", "z_c", "z_d"])?;
    for k in 0..ex.t.len() {
        w.write_record(
            [
                ex.t[k],
                ex.alpha[k][0],
                ex.alpha[k][1],
                ex.alpha[k][2],
                ex.z_c[k],
                z_d_example,
            ]
            .map(|v| format!("{v:.6e}")),
        )?;
    }
    w.flush()?;

    plot_sse(&args.out.join("fig4_sse.png"), &t, &bz, &ba, args.cases)?;
    plot_example(&args.out.join("fig4_example.png"), &ex, z_d_example)?;

    let at = |secs: f64| ((secs / (DT * SAMPLE_EVERY as f64)) as usize).min(t.len() - 1);
    for secs in [1.0, 3.0, 6.0, SECONDS] {
        let k = at(secs);
        println!(
            "t = {:>5.1} s: median SSE (z^c − z^d)² = {:.3e} [{:.3e}, {:.3e}], Σ(α_i − z^c)² = {:.3e} [{:.3e}, {:.3e}]",
            t[k], bz[k].1, bz[k].0, bz[k].2, ba[k].1, ba[k].0, ba[k].2
        );
    }
    println!(
        "converged (|α_i − z^d| and |z^c − z^d| < {CONVERGED_TOL:e} at t = {SECONDS} s): {converged} of {} (seed {}); example case converged: {ex_ok}",
        args.cases, args.seed
    );
    println!("wrote {}", args.out.display());
    Ok(())
}
