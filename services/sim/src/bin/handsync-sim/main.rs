//! `handsync-sim`: the MuJoCo plant on the bus. See services/sim/README.md ("The service").
//!
//! The plant runs on its own OS thread ([`sim_loop`]); this async side starts the node,
//! declares publishers and subscribers, keeps the health detail current and stops everything
//! on SIGINT/SIGTERM (or when `--duration` of simulated time has run).

mod args;
mod convert;
mod counters;
mod outputs;
mod sim_loop;

use anyhow::{Context, Result, anyhow};
use clap::Parser;
use counters::{BurstLog, CommandDrops, Counters};
use handsync_bus::{Node, ServiceState, latest_value_handler};
use handsync_proto::v1 as pb;
use handsync_sim::teacher::RollingTeacher;
use handsync_sim::{Plant, PlantOptions};
use sim_loop::{CommandSlot, Inputs, SimLoop};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Duration;

/// How often the health detail is refreshed (the node publishes health every second).
const HEALTH_REFRESH: Duration = Duration::from_millis(250);

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> Result<()> {
    handsync_bus::cli::init_logging();
    let args = args::Args::parse();
    let mut cfg = args.loop_config()?;
    let bus = args.bus.resolve()?;
    let teacher = match &cfg.teacher {
        Some(script) => {
            let kind = cfg
                .scene
                .object
                .ok_or_else(|| anyhow!("--teacher needs a scene with an object (the cuboid)"))?;
            let start = cfg
                .scene
                .object_pose_in_palm
                .unwrap_or_else(|| handsync_sim::default_object_pose(kind));
            let mut t = RollingTeacher::new(
                script,
                handsync_hand::HandModel::allegro_left(),
                kind,
                start,
                &cfg.scene.initial_hand_q,
            )?;
            // The demonstration starts in the grasp: the hand starts at the first frame.
            cfg.scene.initial_hand_q = t.frame(0.0).hand_q;
            cfg.release_after = None;
            let end = t.duration();
            cfg.duration = Some(cfg.duration.map_or(end, |d| d.min(end)));
            tracing::info!(
                "teacher: {} rolling task(s) of the cuboid over {end:.2} s (seed {})",
                script.tasks,
                script.seed
            );
            Some(t)
        }
        None => None,
    };
    let plant = Plant::new(
        cfg.scene.clone(),
        PlantOptions {
            seed: cfg.seed,
            ..PlantOptions::default()
        },
    )
    .with_context(|| format!("building scene {}", cfg.scene_name))?;

    let node = Node::start(&bus, "sim", &bus.hand).await?;
    node.set_state(ServiceState::Starting, "");
    let _metrics = args.metrics.serve(&node).await?;
    let keys = node.keys().clone();
    let outputs = outputs::Outputs::declare(&node, &cfg.scene_name, teacher.is_some()).await?;

    // Torque commands: the bus subscriber validates (16 finite values), drops (and counts)
    // those from any other source than the configured controller, and writes the latest into
    // a wait-free slot; it also unparks the sim thread, which waits for it in lockstep.
    let counters = Arc::new(Counters::default());
    let waker: Arc<OnceLock<std::thread::Thread>> = Arc::new(OnceLock::new());
    let (to_slot, commands) = latest_value_handler(CommandSlot::EMPTY, CommandSlot::from_message);
    let wake = waker.clone();
    let expected_source = cfg.controller_source.clone();
    let foreign = counters.clone();
    let foreign_log = Mutex::new(BurstLog::new("torque command from another source dropped"));
    let command_sub = node
        .subscribe::<pb::TorqueCommand, _>(&keys.joints_command(), move |m, key| {
            let source = m.header.as_ref().map_or("", |h| h.source.as_str());
            if source != expected_source {
                counters::add(&foreign.commands_foreign, 1);
                if let Ok(mut log) = foreign_log.lock() {
                    let shown: String = source.chars().take(64).collect();
                    log.record(&format_args!(
                        "source {shown:?}; only {expected_source:?} drives the hand (--controller-source)"
                    ));
                }
                return;
            }
            to_slot(m, key);
            if let Some(t) = wake.get() {
                t.unpark();
            }
        })
        .await?;
    let (_dist_sub, disturbances) = node
        .subscribe_channel::<pb::Disturbance>(&keys.sim_disturbance(), 64)
        .await?;
    let (_wrist_sub, wrist) = node
        .subscribe_channel::<pb::WristProfile>(&keys.sim_wrist(), 16)
        .await?;

    let stop = Arc::new(AtomicBool::new(false));
    let inputs = Inputs {
        commands,
        waker: waker.clone(),
        disturbances,
        wrist,
    };
    let sim = SimLoop::new(
        cfg.clone(),
        plant,
        outputs,
        inputs,
        counters.clone(),
        stop.clone(),
        teacher,
    )?;
    let (done_tx, mut done_rx) = tokio::sync::oneshot::channel();
    let thread = std::thread::Builder::new()
        .name("handsync-sim-plant".into())
        .spawn(move || {
            let result = sim.run();
            let _ = done_tx.send(());
            result
        })
        .context("starting the simulation thread")?;
    tracing::info!(
        "sim: scene {}, {:?} at {} Hz ({} physics step(s) per period), hand {}, torque from {:?} only, \
         zero torque after {:.1} ms without a valid command",
        cfg.scene_name,
        cfg.stepping,
        cfg.rate_hz,
        cfg.steps_per_period,
        bus.hand,
        cfg.controller_source,
        cfg.command_timeout.as_secs_f64() * 1e3
    );

    let drops = |s: &handsync_bus::TypedSubscriber| CommandDrops {
        invalid: s.stats().invalid(),
        undecodable: s.stats().decode_errors(),
    };
    let mut tick = tokio::time::interval(HEALTH_REFRESH);
    // One listener for the whole loop: a new one per pass missed a SIGTERM that arrived while
    // the health tick was being handled, and the sim ran on until --duration.
    let shutdown = handsync_bus::cli::shutdown_signal();
    tokio::pin!(shutdown);
    let signalled = loop {
        tokio::select! {
            _ = tick.tick() => node.set_state(ServiceState::Running, &counters.detail(drops(&command_sub))),
            _ = &mut done_rx => break false,
            _ = &mut shutdown => break true,
        }
    };
    stop.store(true, Ordering::Relaxed);
    if let Some(t) = waker.get() {
        t.unpark();
    }
    let result = tokio::task::spawn_blocking(move || thread.join())
        .await
        .map_err(|e| anyhow!("joining the simulation thread: {e}"))?
        .map_err(|_| anyhow!("the simulation thread panicked"))?;
    let detail = counters.detail(drops(&command_sub));
    tracing::info!(
        "sim stopped ({}): {detail}",
        if signalled {
            "signal"
        } else {
            "duration reached or error"
        }
    );
    drop(command_sub);
    node.stop().await?;
    result.map_err(|e| anyhow!("the simulation failed: {e}"))
}
