//! Fig. 8 and Fig. 9 of Khadivar & Billard (Section VII-A), against the simulated hand over
//! the bus: the hand fixed in the three gravity poses (`handsync-sim --gravity x|y|z`, scene
//! `hand`, lockstep), fingertips driven rest → ready → a sequence of targets by task goals
//! (coupled DS, Eq. 5–10, z^d = 0), once with the adaptive controller (Eq. 11–14, gains from
//! zero, κ* = [0.15, 0.12, 0.1, 0.05], ε = 0.02) and once with Passive-DS
//! (`--controller passive-ds`).
//!
//! ```text
//! cargo build -p handsync-sim -p handsync-controller --bins
//! cargo run -p handsync-controller --example fig8_9_gravity_poses -- --replicates 20
//! ```
//! (`HANDSYNC_SIM_BIN=target/release/handsync-sim` runs the release binaries, much faster.)
//!
//! Targets: fingertip positions (palm frame) of fixed joint configurations, each perturbed
//! per replicate by a seeded uniform ±`--jitter` rad per joint (the simulation is
//! deterministic, so replicates differ only by that); both controllers and all poses see the
//! same targets in a replicate. Segment m (a TaskGoal x⁽ᵐ⁾ → x⁽ᵐ⁺¹⁾) lasts `--ready-s`
//! (rest → ready, default 3) or `--segment-s` (each target, default 2) simulated seconds.
//! Tracking error: x_i − x⁽ᵐ⁺¹⁾ per Cartesian axis; the Fig 9 RMSE is over the last
//! `--window-s` (default 0.5) of each target segment, all four fingers.
//! Measured (20 replicates, release binaries, 2026-12-15, with the gain box of
//! `AdaptationParams`): the adaptive controller's RMSE is below Passive-DS's on every axis in
//! poses y and z (y: 4.91/5.81/5.28 vs 6.03/9.28/6.95 mm; z: 6.01/6.38/7.20 vs
//! 7.84/6.95/8.23 mm) and on x and y in pose x (8.23/7.12 vs 10.71/8.85 mm); on z in pose x it
//! is not (9.67 ± 5.05 vs 8.00 ± 1.79 mm; before the box 8.66 ± 3.92 vs 8.11 ± 1.28).
//! `--poses z --save-gains FILE` keeps the adaptive gains of pose z, replicate 0 (Algorithm 1:
//! stored as the next trial's initial guess). The adaptive error is still falling at the end
//! of each 2 s segment, so this "steady state" is the segment's tail, not a converged value.
//! The reported κⱼ = −(Ψ_ζ)ⱼⱼ stays near 0 (index finger, mean final κ ≤ 0.026), far from κ*:
//! with Eq. 14 as printed the regulation −SΥΨ is a leakage towards 0 whose activation S never
//! exceeds εⱼ = 0.02, and κ* only scales its rate, so nothing draws κ to κ*.
//! Writes under `out/fig8_9/`: `fig9_rmse.csv` (one row per pose × controller × replicate,
//! mm), `fig8_trace.csv` (per telemetry sample: mean fingertip error, index-finger κ),
//! `fig9_rmse.png`, `fig8_kappa.png`, `fig8_error.png`.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use handsync_bus::testing::{connected_peer_when_listening, free_port, listening_peer, within};
use handsync_bus::{Node, NodeOptions, Qos};
use handsync_hand::{Finger, HandModel};
use handsync_proto::v1 as pb;
use nalgebra::SVector;
use plotters::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tokio::process::Command;

mod support;
use support::{controller_binary, sim_binary, spawn_controller};

const POSES: [&str; 3] = ["x", "y", "z"];
const CONTROLLERS: [&str; 2] = ["adaptive", "passive-ds"];
const KAPPA_STAR: [f64; 4] = [0.15, 0.12, 0.1, 0.05];

/// The sim's start (handsync-sim's PREGRASP_Q), then ready and three targets (per finger:
/// index, middle, ring, thumb).
const REST: [[f64; 4]; 4] = [
    [0.0, 0.3, 0.3, 0.3],
    [0.0, 0.3, 0.3, 0.3],
    [0.0, 0.3, 0.3, 0.3],
    [1.2, 0.3, 0.2, 0.2],
];
const TARGETS: [[[f64; 4]; 4]; 4] = [
    // ready
    [
        [0.0, 0.5, 0.5, 0.4],
        [0.0, 0.5, 0.5, 0.4],
        [0.0, 0.5, 0.5, 0.4],
        [1.2, 0.5, 0.4, 0.4],
    ],
    [
        [0.1, 0.7, 0.4, 0.3],
        [0.05, 0.7, 0.4, 0.3],
        [0.0, 0.7, 0.4, 0.3],
        [1.3, 0.4, 0.5, 0.3],
    ],
    [
        [-0.1, 0.4, 0.7, 0.5],
        [-0.05, 0.4, 0.7, 0.5],
        [0.0, 0.4, 0.7, 0.5],
        [1.1, 0.6, 0.3, 0.5],
    ],
    [
        [0.0, 0.6, 0.6, 0.5],
        [0.0, 0.6, 0.6, 0.5],
        [0.0, 0.6, 0.6, 0.5],
        [1.25, 0.5, 0.5, 0.4],
    ],
];

struct Opts {
    replicates: usize,
    jitter: f64,
    ready_s: f64,
    segment_s: f64,
    window_s: f64,
    seed: u64,
    /// Where to keep the adaptive controller's final gains of replicate 0 in pose z (Algorithm
    /// 1's "store the trained Ψ_ζ and Ψ_r ... initial guess for new trials").
    save_gains: Option<PathBuf>,
    /// Only these gravity poses.
    poses: Vec<&'static str>,
}

fn text_flag<'a>(args: &'a [String], name: &str) -> Result<Option<&'a str>> {
    match args.iter().position(|a| a == name) {
        Some(i) => Ok(Some(
            args.get(i + 1)
                .with_context(|| format!("{name} takes a value"))?,
        )),
        None => Ok(None),
    }
}

fn flag(args: &[String], name: &str, default: f64) -> Result<f64> {
    match args.iter().position(|a| a == name) {
        Some(i) => {
            let v: f64 = args
                .get(i + 1)
                .context("flag value")?
                .parse()
                .with_context(|| format!("{name} takes a number"))?;
            if !v.is_finite() || v < 0.0 {
                bail!("{name} must be a finite number ≥ 0");
            }
            Ok(v)
        }
        None => Ok(default),
    }
}

/// One telemetry sample of one run.
struct Sample {
    t: f64,
    segment: usize,
    /// x_i − target per finger, metres.
    err: [[f64; 3]; 4],
    kappa_index: [f64; 4],
}

struct Run {
    pose: &'static str,
    controller: &'static str,
    replicate: usize,
    samples: Vec<Sample>,
    /// Steady-state RMSE per axis (mm).
    rmse_mm: [f64; 3],
}

/// Fingertip waypoints (palm frame) of one replicate: rest, ready, targets.
fn waypoints(model: &HandModel, replicate: usize, opts: &Opts) -> Vec<[[f64; 3]; 4]> {
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed + replicate as u64);
    let tip = |f: Finger, q: [f64; 4]| {
        let p = model.fingertip_position(f, &SVector::<f64, 4>::from(q));
        [p.x, p.y, p.z]
    };
    let mut out = vec![Finger::ALL.map(|f| tip(f, REST[f.index()]))];
    for target in TARGETS {
        out.push(Finger::ALL.map(|f| {
            let limits = model.joint_limits(f);
            let mut q = target[f.index()];
            for (j, qj) in q.iter_mut().enumerate() {
                let d = if opts.jitter > 0.0 {
                    rng.random_range(-opts.jitter..opts.jitter)
                } else {
                    0.0
                };
                *qj = (*qj + d).clamp(limits[j].0, limits[j].1);
            }
            tip(f, q)
        }));
    }
    out
}

fn goal(from: &[[f64; 3]; 4], to: &[[f64; 3]; 4], name: &str) -> pb::TaskGoal {
    let v = |p: [f64; 3]| pb::Vec3 {
        x: p[0],
        y: p[1],
        z: p[2],
    };
    pb::TaskGoal {
        header: None,
        z_desired: 0.0,
        object_target_position: None,
        object_target_orientation: None,
        fingers: [
            pb::Finger::Index,
            pb::Finger::Middle,
            pb::Finger::Ring,
            pb::Finger::Thumb,
        ]
        .iter()
        .enumerate()
        .map(|(i, f)| pb::FingerAttractors {
            finger: *f as i32,
            role: pb::FingerRole::Contributing as i32,
            x1: vec![v(from[i])],
            x2: vec![v(to[i])],
        })
        .collect(),
        name: name.into(),
    }
}

async fn run_one(
    sim: &Path,
    pose: &'static str,
    controller: &'static str,
    replicate: usize,
    way: &[[[f64; 3]; 4]],
    opts: &Opts,
) -> Result<Run> {
    let ctrl_bin = controller_binary(sim)?;
    let segments = way.len() - 1;
    let total = opts.ready_s + opts.segment_s * (segments - 1) as f64;
    let (session, observer) = listening_peer().await.map_err(anyhow::Error::msg)?;
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let mut sim_child = Command::new(sim)
        .args(["--listen", &endpoint, "--connect", &observer])
        .args([
            "--stepping",
            "lockstep",
            "--scene",
            "hand",
            "--gravity",
            pose,
        ])
        // Strict lockstep even on a loaded machine: wait for the answering command.
        .args(["--lockstep-timeout-ms", "1000"])
        .args(["--duration", &(total + 30.0).to_string()])
        .env("RUST_LOG", "warn")
        .kill_on_drop(true)
        .spawn()
        .context("spawn handsync-sim")?;
    let node =
        Node::with_session(session, "left", "observer", "fig8", NodeOptions::default()).await?;
    let keys = node.keys().clone();
    let models = std::env::temp_dir().join(format!(
        "handsync-fig8-{}-{pose}-{controller}-{replicate}",
        std::process::id()
    ));
    let listen = format!("tcp/127.0.0.1:{}", free_port()?);
    let keep_gains = opts
        .save_gains
        .as_ref()
        .filter(|_| controller == "adaptive" && pose == "z" && replicate == 0);
    let mut extra = vec!["--controller", controller];
    if keep_gains.is_some() {
        extra.push("--save-gains");
    }
    let mut ctrl = spawn_controller(&ctrl_bin, &endpoint, &listen, &models, &extra)?;
    let ctrl_session = connected_peer_when_listening(&listen, Duration::from_secs(10))
        .await
        .map_err(anyhow::Error::msg)?;
    let ctrl_node = Node::with_session(
        ctrl_session,
        "left",
        "observer",
        "fig8c",
        NodeOptions::default(),
    )
    .await?;
    // Goals go straight to the controller's session (the sim does not route between peers).
    let goals = ctrl_node
        .publisher::<pb::TaskGoal>(&keys.task_goal(), Qos::Reliable)
        .await?;
    let (_s, mut states) = node
        .subscribe_channel::<pb::JointState>(&keys.joints_state(), 65536)
        .await?;
    let (_t, mut telemetry) = ctrl_node
        .subscribe_channel::<pb::ControllerTelemetry>(&keys.controller_telemetry(), 65536)
        .await?;

    let mut samples = Vec::new();
    let mut sim_t = 0.0;
    // (segment index, its start in simulated time)
    let mut current: Option<(usize, f64)> = None;
    let start_of = |m: usize| {
        if m == 0 {
            0.0
        } else {
            opts.ready_s + opts.segment_s * (m - 1) as f64
        }
    };
    let run = async {
        loop {
            tokio::select! {
                status = sim_child.wait() => {
                    let s = status?;
                    bail!("handsync-sim exited early ({s})");
                }
                m = states.recv() => {
                    if let Some(h) = m.and_then(|(_, st)| st.header) {
                        sim_t = h.stamp_ns as f64 * 1e-9;
                    }
                }
                m = telemetry.recv() => {
                    let Some((_, t)) = m else { continue };
                    let t0 = match current {
                        None => {
                            goals.put(goal(&way[0], &way[1], "ready")).await.map_err(anyhow::Error::msg)?;
                            current = Some((0, sim_t));
                            continue;
                        }
                        Some((_, t0)) => t0,
                    };
                    let rel = sim_t - t0;
                    if rel >= total {
                        return Ok(());
                    }
                    let (seg, _) = current.context("segment")?;
                    if seg + 1 < segments && rel >= start_of(seg + 1) {
                        let n = seg + 1;
                        goals.put(goal(&way[n], &way[n + 1], &format!("target {n}"))).await.map_err(anyhow::Error::msg)?;
                        current = Some((n, t0));
                    }
                    if t.mode != pb::ControlMode::Active as i32 || t.fingers.len() != 4 {
                        continue;
                    }
                    let (seg, _) = current.context("segment")?;
                    let target = &way[seg + 1];
                    let mut err = [[0.0; 3]; 4];
                    for (i, e) in err.iter_mut().enumerate() {
                        let p = t.fingers[i].position.unwrap_or_default();
                        *e = [p.x - target[i][0], p.y - target[i][1], p.z - target[i][2]];
                    }
                    let mut kappa_index = [f64::NAN; 4];
                    for (k, s) in t.fingers[0].stiffness.iter().take(4).enumerate() {
                        kappa_index[k] = *s;
                    }
                    samples.push(Sample { t: rel, segment: seg, err, kappa_index });
                }
            }
        }
    };
    let result = within(Duration::from_secs(900), run)
        .await
        .map_err(anyhow::Error::msg);
    // SAFETY: signalling our own child by its pid.
    unsafe { libc::kill(ctrl.id().unwrap_or(0) as i32, libc::SIGTERM) };
    let _ = within(Duration::from_secs(5), ctrl.wait()).await;
    let _ = sim_child.start_kill();
    let _ = sim_child.wait().await;
    if let Some(to) = keep_gains {
        let from = models.join("controller/gains-left.json");
        match std::fs::copy(&from, to) {
            Ok(_) => println!(
                "adaptive gains of pose z, replicate 0 saved to {}",
                to.display()
            ),
            Err(e) => eprintln!("saving gains {} -> {}: {e}", from.display(), to.display()),
        }
    }
    let _ = std::fs::remove_dir_all(&models);
    result??;

    let mut sum = [0.0; 3];
    let mut n = 0usize;
    for s in &samples {
        if s.segment == 0 {
            continue;
        }
        let end = start_of(s.segment + 1).min(total);
        if s.t < end - opts.window_s {
            continue;
        }
        for e in &s.err {
            for a in 0..3 {
                sum[a] += e[a] * e[a];
            }
            n += 1;
        }
    }
    if n == 0 {
        bail!("{pose}/{controller}: no ACTIVE telemetry in the steady-state windows");
    }
    let rmse_mm = sum.map(|s| (s / n as f64).sqrt() * 1e3);
    Ok(Run {
        pose,
        controller,
        replicate,
        samples,
        rmse_mm,
    })
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let opts = Opts {
        replicates: flag(&args, "--replicates", 20.0)? as usize,
        jitter: flag(&args, "--jitter", 0.05)?,
        ready_s: flag(&args, "--ready-s", 3.0)?,
        segment_s: flag(&args, "--segment-s", 2.0)?,
        window_s: flag(&args, "--window-s", 0.5)?,
        seed: flag(&args, "--seed", 1.0)? as u64,
        save_gains: text_flag(&args, "--save-gains")?.map(PathBuf::from),
        poses: match text_flag(&args, "--poses")? {
            None => POSES.to_vec(),
            Some(list) => {
                let mut v = Vec::new();
                for p in list.split(',') {
                    v.push(
                        *POSES
                            .iter()
                            .find(|q| **q == p)
                            .with_context(|| format!("--poses: {p} is not one of x, y, z"))?,
                    );
                }
                v
            }
        },
    };
    if opts.replicates == 0 || opts.window_s >= opts.segment_s {
        bail!("--replicates must be ≥ 1 and --window-s < --segment-s");
    }
    let sim = sim_binary()?;
    let model = HandModel::allegro_left();
    let mut runs = Vec::new();
    for r in 0..opts.replicates {
        let way = waypoints(&model, r, &opts);
        for &pose in &opts.poses {
            for controller in CONTROLLERS {
                let run = run_one(&sim, pose, controller, r, &way, &opts).await?;
                println!(
                    "replicate {r} pose {pose} {controller:>10}: RMSE x {:.2} y {:.2} z {:.2} mm ({} samples)",
                    run.rmse_mm[0],
                    run.rmse_mm[1],
                    run.rmse_mm[2],
                    run.samples.len()
                );
                runs.push(run);
            }
        }
    }

    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../out/fig8_9");
    std::fs::create_dir_all(&dir)?;
    let mut w = csv::Writer::from_path(dir.join("fig9_rmse.csv"))?;
    w.write_record([
        "pose",
        "controller",
        "replicate",
        "rmse_x_mm",
        "rmse_y_mm",
        "rmse_z_mm",
    ])?;
    for r in &runs {
        w.write_record(
            [
                r.pose.to_string(),
                r.controller.to_string(),
                r.replicate.to_string(),
            ]
            .into_iter()
            .chain(r.rmse_mm.iter().map(|v| format!("{v:.4}"))),
        )?;
    }
    w.flush()?;
    let mut w = csv::Writer::from_path(dir.join("fig8_trace.csv"))?;
    w.write_record([
        "pose",
        "controller",
        "replicate",
        "t_s",
        "segment",
        "mean_error_mm",
        "kappa_ff_j0",
        "kappa_ff_j1",
        "kappa_ff_j2",
        "kappa_ff_j3",
    ])?;
    for r in &runs {
        for s in &r.samples {
            w.write_record(
                [
                    r.pose.to_string(),
                    r.controller.to_string(),
                    r.replicate.to_string(),
                    format!("{:.4}", s.t),
                    s.segment.to_string(),
                    format!("{:.4}", mean_error_mm(s)),
                ]
                .into_iter()
                .chain(s.kappa_index.iter().map(|k| format!("{k:.5}"))),
            )?;
        }
    }
    w.flush()?;

    // Summary: mean ± sd over replicates.
    let mut summary = Vec::new();
    for pose in POSES {
        for controller in CONTROLLERS {
            let rs: Vec<&Run> = runs
                .iter()
                .filter(|r| r.pose == pose && r.controller == controller)
                .collect();
            let stats = [0, 1, 2].map(|a| mean_sd(rs.iter().map(|r| r.rmse_mm[a])));
            println!(
                "pose {pose} {controller:>10}: RMSE mm (mean ± sd over {}) x {:.2} ± {:.2}  y {:.2} ± {:.2}  z {:.2} ± {:.2}",
                rs.len(),
                stats[0].0,
                stats[0].1,
                stats[1].0,
                stats[1].1,
                stats[2].0,
                stats[2].1
            );
            summary.push((pose, controller, stats));
        }
    }
    for pose in POSES {
        let final_kappa = runs
            .iter()
            .filter(|r| r.pose == pose && r.controller == "adaptive")
            .filter_map(|r| r.samples.last().map(|s| s.kappa_index))
            .collect::<Vec<_>>();
        let mean = [0, 1, 2, 3]
            .map(|j| final_kappa.iter().map(|k| k[j]).sum::<f64>() / final_kappa.len() as f64);
        println!(
            "pose {pose} adaptive: final index-finger κ (mean over replicates) {:?} vs κ* {KAPPA_STAR:?}",
            mean.map(|k| (k * 1e4).round() / 1e4)
        );
    }
    plot_rmse(&dir.join("fig9_rmse.png"), &summary)?;
    plot_kappa(&dir.join("fig8_kappa.png"), &runs)?;
    plot_error(&dir.join("fig8_error.png"), &runs)?;
    println!("wrote {}", dir.display());
    Ok(())
}

fn mean_error_mm(s: &Sample) -> f64 {
    s.err
        .iter()
        .map(|e| (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt())
        .sum::<f64>()
        / 4.0
        * 1e3
}

fn mean_sd(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = v.collect();
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

type Summary<'a> = [(&'a str, &'a str, [(f64, f64); 3])];

fn plot_rmse(path: &Path, summary: &Summary) -> Result<()> {
    let ymax = summary
        .iter()
        .flat_map(|s| s.2.iter().map(|(m, sd)| m + sd))
        .fold(1.0, f64::max)
        * 1.15;
    let root = BitMapBackend::new(path, (1000, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Fig. 9: steady-state tracking RMSE per axis (red: adaptive, blue: Passive-DS)",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..12.0, 0.0..ymax)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .x_desc("gravity pose g and Cartesian axis")
        .y_desc("RMSE [mm]")
        .draw()?;
    let colors = [RGBColor(200, 40, 40), RGBColor(30, 90, 200)];
    for (p, pose) in POSES.iter().enumerate() {
        for (c, controller) in CONTROLLERS.iter().enumerate() {
            let Some(s) = summary.iter().find(|s| s.0 == *pose && s.1 == *controller) else {
                continue;
            };
            for a in 0..3 {
                let x0 = p as f64 * 4.0 + a as f64 + 0.1 + c as f64 * 0.4;
                let (m, sd) = s.2[a];
                chart.draw_series([Rectangle::new(
                    [(x0, 0.0), (x0 + 0.38, m)],
                    colors[c].filled(),
                )])?;
                chart.draw_series([PathElement::new(
                    vec![(x0 + 0.19, m - sd), (x0 + 0.19, m + sd)],
                    BLACK,
                )])?;
                if c == 0 {
                    chart.draw_series([Text::new(
                        format!("g{pose}: {}", ["x", "y", "z"][a]),
                        (x0 + 0.1, ymax * 0.97),
                        ("sans-serif", 15),
                    )])?;
                }
            }
        }
    }
    root.present()?;
    Ok(())
}

type TimeChart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// One panel of a figure against simulated time: caption, axes 0..t_end × 0..ymax, mesh.
fn time_panel<'a, 'b>(
    panel: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    caption: &str,
    font: u32,
    t_end: f64,
    ymax: f64,
    y_desc: &str,
) -> Result<TimeChart<'a, 'b>> {
    let mut chart = ChartBuilder::on(panel)
        .caption(caption, ("sans-serif", font))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..t_end, 0.0..ymax)?;
    chart
        .configure_mesh()
        .x_desc("simulated time [s]")
        .y_desc(y_desc)
        .draw()?;
    Ok(chart)
}

fn plot_kappa(path: &Path, runs: &[Run]) -> Result<()> {
    let root = BitMapBackend::new(path, (1200, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 3));
    let colors = [
        RGBColor(200, 40, 40),
        RGBColor(30, 150, 60),
        RGBColor(30, 90, 200),
        RGBColor(160, 60, 160),
    ];
    for (panel, pose) in panels.iter().zip(POSES) {
        let Some(run) = runs
            .iter()
            .find(|r| r.pose == pose && r.controller == "adaptive")
        else {
            continue;
        };
        let t_end = run.samples.last().map_or(1.0, |s| s.t);
        let ymax = run
            .samples
            .iter()
            .flat_map(|s| s.kappa_index)
            .filter(|k| k.is_finite())
            .fold(0.2, f64::max)
            * 1.1;
        let mut chart = time_panel(
            panel,
            &format!("index κ (adaptive), gravity {pose}"),
            18,
            t_end,
            ymax,
            "κ",
        )?;
        for j in 0..4 {
            let c = colors[j];
            chart.draw_series(LineSeries::new(
                run.samples.iter().map(|s| (s.t, s.kappa_index[j])),
                c.stroke_width(2),
            ))?;
            chart.draw_series(DashedLineSeries::new(
                [(0.0, KAPPA_STAR[j]), (t_end, KAPPA_STAR[j])],
                6,
                4,
                c.into(),
            ))?;
        }
    }
    root.present()?;
    Ok(())
}

fn plot_error(path: &Path, runs: &[Run]) -> Result<()> {
    let root = BitMapBackend::new(path, (1200, 420)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 3));
    let colors = [RGBColor(200, 40, 40), RGBColor(30, 90, 200)];
    for (panel, pose) in panels.iter().zip(POSES) {
        let of_pose: Vec<&Run> = runs
            .iter()
            .filter(|r| r.pose == pose && r.replicate == 0)
            .collect();
        let t_end = of_pose
            .iter()
            .filter_map(|r| r.samples.last().map(|s| s.t))
            .fold(1.0, f64::max);
        let ymax = of_pose
            .iter()
            .flat_map(|r| r.samples.iter().map(mean_error_mm))
            .fold(1.0, f64::max)
            * 1.05;
        let mut chart = time_panel(
            panel,
            &format!("mean fingertip error, gravity {pose} (replicate 0)"),
            16,
            t_end,
            ymax,
            "‖x − target‖ [mm]",
        )?;
        for run in of_pose {
            let c = if run.controller == "adaptive" {
                colors[0]
            } else {
                colors[1]
            };
            chart.draw_series(LineSeries::new(
                run.samples.iter().map(|s| (s.t, mean_error_mm(s))),
                c.stroke_width(2),
            ))?;
        }
    }
    root.present()?;
    Ok(())
}
