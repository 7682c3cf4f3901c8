//! Lockstep with and without the bus round trip, in the same run.
//!
//! `cargo bench -p handsync-sim --bench lockstep_bus [-- <scene>]` (default cuboid).
//!
//! * in process: the library's `Plant`, one command + one 1 ms physics step per period, timed
//!   one by one (what lockstep costs with no bus at all);
//! * over the bus: the real `handsync-sim` binary in `--stepping lockstep` on an isolated
//!   loopback zenoh session, with a controller stand-in in this process answering every joint
//!   state with a torque command (`state_sequence` = the state's sequence). The per-step time is
//!   the interval between consecutive joint states as this process receives them: step +
//!   sensor publishing + state out + command back.
//!
//! Same scene and torques in both; the first `WARMUP` periods are not timed.

use handsync_bus::testing::{free_port, listening_peer, within};
use handsync_bus::{Node, NodeOptions, Percentiles, Qos};
use handsync_proto::{JointState, TorqueCommand};
use handsync_sim::{GravityPose, Plant, PlantOptions, SceneConfig};
use std::time::{Duration, Instant};

const SQUEEZE: [f64; 16] = [
    0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.5, 0.3, 0.3, 0.3,
];
const WARMUP: usize = 500;
const STEPS: usize = 5000;

fn in_process(scene: &str) -> Result<(f64, Percentiles), Box<dyn std::error::Error>> {
    let mut config = SceneConfig::named(scene)?;
    config.gravity = GravityPose::Z;
    let mut plant = Plant::new(config, PlantOptions::default())?;
    plant.start()?;
    let mut times = Vec::with_capacity(STEPS);
    for k in 0..WARMUP + STEPS {
        let t = Instant::now();
        plant.command(Some(k as u64 + 1), &SQUEEZE)?;
        plant.step()?;
        // what the service reads out each period
        std::hint::black_box((plant.joint_state(), plant.take_tactile()));
        if k >= WARMUP {
            times.push(t.elapsed());
        }
    }
    let total: Duration = times.iter().sum();
    let p = Percentiles::of(&mut times).ok_or("no samples")?;
    Ok((STEPS as f64 / total.as_secs_f64(), p))
}

async fn over_the_bus(scene: &str) -> Result<(f64, Percentiles), Box<dyn std::error::Error>> {
    let (session, endpoint) = listening_peer().await?;
    let node = Node::with_session(session, "left", "bench", "ctl", NodeOptions::default()).await?;
    let keys = node.keys().clone();
    let (_sub, mut states) = node
        .subscribe_channel::<JointState>(&keys.joints_state(), 1 << 14)
        .await?;
    let command = node
        .publisher::<TorqueCommand>(&keys.joints_command(), Qos::Control)
        .await?;
    let duration = format!("{}", (WARMUP + STEPS) as f64 * 1e-3);
    let listen = format!("tcp/127.0.0.1:{}", free_port()?);
    let mut child = tokio::process::Command::new(env!("CARGO_BIN_EXE_handsync-sim"))
        .args([
            "--hand",
            "left",
            "--connect",
            &endpoint,
            "--listen",
            &listen,
        ])
        .args(["--scene", scene, "--stepping", "lockstep"])
        .args(["--controller-source", "bench/ctl"])
        .args(["--lockstep-timeout-ms", "1000", "--duration", &duration])
        .env("RUST_LOG", "error")
        .stdout(std::process::Stdio::null())
        .kill_on_drop(true)
        .spawn()?;
    let mut arrivals = Vec::with_capacity(WARMUP + STEPS + 1);
    within(Duration::from_secs(120), async {
        while let Some((_, js)) = states.recv().await {
            arrivals.push(Instant::now());
            let seq = js.header.as_ref().map_or(0, |h| h.sequence);
            let answer = TorqueCommand {
                torque: SQUEEZE.to_vec(),
                state_sequence: seq,
                ..Default::default()
            };
            if command.put(answer).await.is_err() || arrivals.len() > WARMUP + STEPS {
                break;
            }
        }
    })
    .await?;
    let _ = within(Duration::from_secs(10), child.wait()).await;
    if arrivals.len() < WARMUP + STEPS {
        return Err(format!("only {} states arrived", arrivals.len()).into());
    }
    let timed = &arrivals[WARMUP..];
    let mut steps: Vec<Duration> = timed.windows(2).map(|w| w[1] - w[0]).collect();
    let span = timed[timed.len() - 1] - timed[0];
    let n = steps.len();
    let p = Percentiles::of(&mut steps).ok_or("no samples")?;
    Ok((n as f64 / span.as_secs_f64(), p))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let scene = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .unwrap_or_else(|| "cuboid".into());
    println!(
        "scene {scene}, 1 ms physics step, 1 step per lockstep period; {WARMUP} untimed then {STEPS} timed"
    );
    let (rate_local, p_local) = in_process(&scene)?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let (rate_bus, p_bus) = runtime.block_on(over_the_bus(&scene))?;
    println!("{:<40} {:>10}", "", "steps/s");
    println!("{:<40} {:>10.0}", "in process (Plant, no bus)", rate_local);
    println!(
        "{:<40} {:>10.0}",
        "lockstep over zenoh (binary + ctl)", rate_bus
    );
    println!("{}", Percentiles::header());
    println!("{}", p_local.row("per step, in process"));
    println!("{}", p_bus.row("per step, lockstep over zenoh"));
    println!(
        "bus round trip overhead per step (p50): {:.1} µs",
        p_bus.p50 - p_local.p50
    );
    Ok(())
}
