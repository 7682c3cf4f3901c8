//! Fig. 6 of Khadivar & Billard, against the simulated hand over the bus: the coupled grasp
//! approach (Eq. 9–10, built-in approach plan, adaptive gains from zero) with the thumb
//! blocked for 2 s (handsync-sim's BLOCK_FINGER disturbance: an equality constraint holds its
//! four joints). The other fingers should wait and all converge together after the release.
//! What "wait" is under Eq. 10: with the thumb held at α_th, z^c stops falling once the others
//! reach αᵢ = (z^d + α_th)/2, so they stop there (halfway to the goal), neither running on to
//! their attractors nor retracting. The example prints the largest |αᵢ − α_thumb| during the
//! block, the others' α at its end against that fixed point, and the largest retraction.
//!
//! ```text
//! cargo build -p handsync-sim --bins && cargo run -p handsync-controller --example fig6_blocked_thumb
//! ```
//! Writes `out/fig6/fig6.csv` and `out/fig6/fig6.png` (repository root). Flags:
//! `--block-at S` (simulated s after the first ACTIVE cycle, default 0.3), `--block-for S`
//! (default 2.0), `--seconds S` (simulated, default 7). The object is held (`--hold-object`):
//! the figure is about coordination, and without the thumb the cuboid would fall.
//! Simulated time: the stamp (SIM clock) of the latest joint state seen when a telemetry
//! sample arrives.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result, bail};
use handsync_bus::testing::{free_port, listening_peer, within};
use handsync_bus::{Node, NodeOptions, Qos};
use handsync_proto::v1 as pb;
use plotters::prelude::*;
use tokio::process::Command;

mod support;
use support::{controller_binary, sim_binary, spawn_controller};

struct Sample {
    t: f64,
    alpha: [f64; 4],
    z_c: f64,
    z_d: f64,
}

fn flag(args: &[String], name: &str, default: f64) -> Result<f64> {
    match args.iter().position(|a| a == name) {
        Some(i) => args
            .get(i + 1)
            .context("flag value")?
            .parse()
            .with_context(|| format!("{name} takes a number")),
        None => Ok(default),
    }
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let block_at = flag(&args, "--block-at", 0.3)?;
    let block_for = flag(&args, "--block-for", 2.0)?;
    let seconds = flag(&args, "--seconds", 7.0)?;
    let sim = sim_binary()?;
    let ctrl_bin = controller_binary(&sim)?;
    let (session, observer) = listening_peer().await.map_err(anyhow::Error::msg)?;
    let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
    let mut sim_child = Command::new(&sim)
        .args(["--listen", &endpoint, "--connect", &observer])
        .args([
            "--stepping",
            "lockstep",
            "--scene",
            "cuboid",
            "--hold-object",
        ])
        // Strict lockstep: the sim waits for the controller instead of running ahead.
        .args(["--lockstep-timeout-ms", "1000"])
        .args(["--duration", &seconds.to_string()])
        .env("RUST_LOG", "warn")
        .kill_on_drop(true)
        .spawn()
        .context("spawn handsync-sim")?;
    let node =
        Node::with_session(session, "left", "observer", "fig6", NodeOptions::default()).await?;
    let keys = node.keys().clone();
    let disturb = node
        .publisher::<pb::Disturbance>(&keys.sim_disturbance(), Qos::Reliable)
        .await?;
    // Subscribed before the controller starts, and the controller links to this observer
    // directly: the first ACTIVE cycle is seen (through the sim, a peer that does not route,
    // telemetry arrived only after gossip linked the two, up to ~2 simulated s late).
    let (_s, mut states) = node
        .subscribe_channel::<pb::JointState>(&keys.joints_state(), 65536)
        .await?;
    let (_t, mut telemetry) = node
        .subscribe_channel::<pb::ControllerTelemetry>(&keys.controller_telemetry(), 65536)
        .await?;
    let models = std::env::temp_dir().join(format!("handsync-fig6-{}", std::process::id()));
    let listen = format!("tcp/127.0.0.1:{}", free_port()?);
    let mut ctrl = spawn_controller(
        &ctrl_bin,
        &endpoint,
        &listen,
        &models,
        &["--connect", &observer],
    )?;

    let mut samples: Vec<Sample> = Vec::new();
    let mut sim_t = 0.0;
    let mut first_active: Option<f64> = None;
    let mut blocked_from: Option<f64> = None;
    let run = async {
        loop {
            tokio::select! {
                status = sim_child.wait() => return status.map(|s| s.success()),
                m = states.recv() => {
                    if let Some(h) = m.and_then(|(_, st)| st.header) {
                        sim_t = h.stamp_ns as f64 * 1e-9;
                    }
                }
                m = telemetry.recv() => {
                    let Some((_, t)) = m else { continue };
                    if t.mode != pb::ControlMode::Active as i32 || t.fingers.len() != 4 {
                        continue;
                    }
                    let time = sim_t;
                    let t_active = *first_active.get_or_insert(time);
                    let alpha = [0, 1, 2, 3].map(|i| t.fingers[i].alpha);
                    samples.push(Sample { t: time, alpha, z_c: t.z_coupling, z_d: t.z_desired });
                    if blocked_from.is_none() && time - t_active >= block_at {
                        disturb
                            .put(pb::Disturbance {
                                header: None,
                                kind: pb::DisturbanceKind::BlockFinger as i32,
                                finger: pb::Finger::Thumb as i32,
                                duration_s: block_for,
                                vector: None,
                                mass_fraction: 0.0,
                                frame: String::new(),
                            })
                            .await
                            .map_err(std::io::Error::other)?;
                        blocked_from = Some(time);
                    }
                }
            }
        }
    };
    let ok = within(Duration::from_secs(600), run)
        .await
        .map_err(anyhow::Error::msg)??;
    handsync_bus::sigterm(&ctrl);
    let _ = within(Duration::from_secs(5), ctrl.wait()).await;
    let _ = std::fs::remove_dir_all(&models);
    if !ok {
        bail!("handsync-sim failed");
    }
    let b0 = blocked_from.context("the run ended before the block started")?;
    let b1 = b0 + block_for;

    // Key numbers.
    let gap = |s: &Sample| {
        (0..3)
            .map(|i| (s.alpha[i] - s.alpha[3]).abs())
            .fold(0.0, f64::max)
    };
    let during: Vec<&Sample> = samples.iter().filter(|s| s.t >= b0 && s.t <= b1).collect();
    let max_gap = during.iter().map(|s| gap(s)).fold(0.0, f64::max);
    let others_moved = during
        .first()
        .zip(during.last())
        .map(|(a, b)| {
            (0..3)
                .map(|i| a.alpha[i] - b.alpha[i])
                .fold(f64::MIN, f64::max)
        })
        .unwrap_or(0.0);
    // Eq. 10 with the thumb held at α_th: the others' fixed point αᵢ = z^c solves
    // (n_f + 1) α = z^d + α_th + (n_f − 1) α, i.e. α = (z^d + α_th) / 2 for any n_f: they wait
    // halfway between the blocked finger and the goal.
    let end = during.last().context("no telemetry during the block")?;
    let plateau_eq10 = 0.5 * (end.z_d + end.alpha[3]);
    let plateau = (end.alpha[0] + end.alpha[1] + end.alpha[2]) / 3.0;
    // Retraction: how far another finger went back (α up) from its best progress in the block.
    let mut retract: f64 = 0.0;
    for i in 0..3 {
        let mut best = f64::MAX;
        for s in &during {
            best = best.min(s.alpha[i]);
            retract = retract.max(s.alpha[i] - best);
        }
    }
    // The others' mean speed dα/dt over the block's first and last 0.3 s: waiting shows as
    // slowing down towards the fixed point.
    let speed = |from: f64, to: f64| {
        let w: Vec<&&Sample> = during.iter().filter(|s| s.t >= from && s.t <= to).collect();
        match (w.first(), w.last()) {
            (Some(a), Some(b)) if b.t > a.t => {
                (0..3).map(|i| b.alpha[i] - a.alpha[i]).sum::<f64>() / 3.0 / (b.t - a.t)
            }
            _ => f64::NAN,
        }
    };
    let (speed_first, speed_last) = (speed(b0, b0 + 0.3), speed(b1 - 0.3, b1));
    let last = samples.last().context("no telemetry")?;
    let spread = last.alpha.iter().cloned().fold(f64::MIN, f64::max)
        - last.alpha.iter().cloned().fold(f64::MAX, f64::min);

    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../out/fig6");
    std::fs::create_dir_all(&dir)?;
    let mut w = csv::Writer::from_path(dir.join("fig6.csv"))?;
    w.write_record([
        "t_s", "alpha_ff", "alpha_mf", "alpha_rf", "alpha_th", "z_c", "blocked",
    ])?;
    for s in &samples {
        let blocked = (s.t >= b0 && s.t <= b1) as u8;
        w.write_record(
            [s.t, s.alpha[0], s.alpha[1], s.alpha[2], s.alpha[3], s.z_c]
                .iter()
                .map(|v| format!("{v:.5}"))
                .chain([blocked.to_string()]),
        )?;
    }
    w.flush()?;
    plot(&dir.join("fig6.png"), &samples, b0, b1)?;
    println!(
        "fig6: thumb blocked {b0:.2}–{b1:.2} s (simulated); max |α_i − α_thumb| during the block \
         {max_gap:.3}; largest progress of another finger during the block {others_moved:.3}; \
         at the block's end the others' mean α {plateau:.3} vs Eq. 10's fixed point \
         (z^d + α_thumb)/2 = {plateau_eq10:.3}; their mean dα/dt {speed_first:.3}/s in the \
         block's first 0.3 s, {speed_last:.3}/s in its last; largest retraction {retract:.3}; \
         final α {:?} (spread {spread:.3}) at t = {:.2} s; {} samples → {}",
        last.alpha.map(|a| (a * 1000.0).round() / 1000.0),
        last.t,
        samples.len(),
        dir.display()
    );
    Ok(())
}

fn plot(path: &PathBuf, s: &[Sample], b0: f64, b1: f64) -> Result<()> {
    let t_end = s.last().map_or(1.0, |x| x.t);
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Fig. 6: thumb blocked (shaded), simulated Allegro hand",
            ("sans-serif", 22),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..t_end, 0.0..1.1)?;
    chart
        .configure_mesh()
        .x_desc("simulated time [s]")
        .y_desc("relative distance α")
        .draw()?;
    chart.draw_series([Rectangle::new(
        [(b0, 0.0), (b1, 1.1)],
        RGBColor(200, 200, 200).mix(0.5).filled(),
    )])?;
    let names = ["index", "middle", "ring", "thumb"];
    let colors = [
        RGBColor(200, 40, 40),
        RGBColor(30, 150, 60),
        RGBColor(30, 90, 200),
        RGBColor(160, 60, 160),
    ];
    for i in 0..4 {
        let c = colors[i];
        chart
            .draw_series(LineSeries::new(
                s.iter().map(|x| (x.t, x.alpha[i])),
                c.stroke_width(2),
            ))?
            .label(format!("α {}", names[i]))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    let grey = RGBColor(90, 90, 90);
    chart
        .draw_series(LineSeries::new(
            s.iter()
                .filter(|x| x.t >= b0 && x.t <= b1)
                .map(|x| (x.t, 0.5 * (x.z_d + x.alpha[3]))),
            grey.stroke_width(1),
        ))?
        .label("Eq. 10 fixed point (z^d + α thumb)/2")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey));
    chart
        .draw_series(LineSeries::new(s.iter().map(|x| (x.t, x.z_c)), BLACK))?
        .label("z^c")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
