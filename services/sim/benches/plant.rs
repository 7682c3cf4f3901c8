//! Steps per second and real-time factor of the plant, hand alone and with each object.
//!
//! `cargo bench -p handsync-sim` (set MUJOCO_DYNAMIC_LINK_DIR as for the build). Each scene:
//! fingers-down pose, constant squeeze torques, object released after 0.5 s; 1.0 s of warm-up,
//! then 5 000 timed steps (5 s of simulated time at the default 1 ms step) while the object is
//! grasped. Per-step times are measured one by one; RTF = timestep / mean step time.

use std::time::Instant;

use handsync_sim::{DEFAULT_TIMESTEP, GravityPose, Plant, PlantOptions, SceneConfig};

const SQUEEZE: [f64; 16] = [
    0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.5, 0.3, 0.3, 0.3,
];
const STEPS: usize = 5000;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // `cargo bench` passes --bench; a filter argument selects scenes by name.
    let filter: Option<String> = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    println!(
        "timestep {:.4} s; {STEPS} timed steps per scene",
        DEFAULT_TIMESTEP
    );
    println!(
        "{:<9} {:>12} {:>8} {:>12} {:>12} {:>7}",
        "scene", "steps/s", "RTF", "median µs", "p99 µs", "ncon"
    );
    for name in ["hand", "cuboid", "baseball", "tumbler", "ring", "glass"] {
        if filter.as_deref().is_some_and(|f| !name.contains(f)) {
            continue;
        }
        let mut config = SceneConfig::named(name)?;
        config.gravity = GravityPose::Z;
        let mut plant = Plant::new(config, PlantOptions::default())?;
        plant.start()?;
        plant.command(None, &SQUEEZE)?;
        plant.advance(0.5)?;
        if plant.scene().object.is_some() {
            plant.release_object()?;
        }
        plant.advance(0.5)?;
        let mut times = Vec::with_capacity(STEPS);
        let mut contacts = 0usize;
        let wall = Instant::now();
        for _ in 0..STEPS {
            let t = Instant::now();
            plant.step()?;
            times.push(t.elapsed().as_secs_f64());
            contacts += plant.mujoco().ncon() as usize;
        }
        let total = wall.elapsed().as_secs_f64();
        times.sort_by(f64::total_cmp);
        let mean = times.iter().sum::<f64>() / STEPS as f64;
        println!(
            "{:<9} {:>12.0} {:>8.1} {:>12.1} {:>12.1} {:>7.1}",
            name,
            STEPS as f64 / total,
            plant.timestep() / mean,
            percentile(&times, 0.5) * 1e6,
            percentile(&times, 0.99) * 1e6,
            contacts as f64 / STEPS as f64
        );
    }
    Ok(())
}
