//! handsync-controller: the coupled-DS adaptive finger controller (Khadivar & Billard,
//! Sections IV–V) wired to the bus.
//!
//! Threads: the real-time loop (the library's `RtThread`, SCHED_FIFO/pinned where
//! permitted), the command publisher (`publisher`), zenoh's callback threads (writing the
//! wait-free input slots) and tokio (telemetry, status, health); with `--trigger callback` the
//! zenoh thread delivering the joint state runs the cycle and publishes (the library's
//! `CallbackLoop`) and a watchdog thread replaces the loop thread. See the crate README.

mod args;
mod control;
mod convert;
mod cycles;
mod gains;
mod plan_fit;
mod plans;
mod publisher;
mod repeat_log;
mod scheduled_goal;
mod telemetry;

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use anyhow::Context;
use clap::Parser;
use handsync_bus::{Node, Qos};
use handsync_controller::{AdaptationParams, BusEnds, HandFinger, HandWorkspace, PlanFeed};
use handsync_hand::HandModel;
use handsync_proto::v1 as pb;

use args::{Args, ControllerArg};
use control::{Loop, build_loop, finish};
use cycles::{Running, start_cycles};
use gains::{gains_path, load_initial_gains};
use plan_fit::PlanFit;
use plans::Plans;

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    handsync_bus::cli::init_logging();
    // Installed first: a SIGTERM during start-up still gets the clean stop.
    let shutdown = handsync_bus::cli::shutdown_signal();
    let args = Args::parse();
    let bus = args.bus.resolve()?;
    handsync_controller::now_ns();
    let model = Arc::new(HandModel::allegro_left());
    anyhow::ensure!(
        args.workspace_margin.is_finite() && args.workspace_margin >= 0.0,
        "--workspace-margin must be ≥ 0"
    );
    anyhow::ensure!(
        args.workspace_clamp.is_finite() && args.workspace_clamp >= 0.0,
        "--workspace-clamp must be ≥ 0"
    );
    // Plans whose attractors no finger can reach are refused on the bus thread; those just
    // beyond reach are projected onto it.
    let fit = PlanFit::new(
        HandWorkspace::of(&HandFinger::all(model.clone()), args.workspace_margin),
        args.workspace_clamp,
    );
    let feed = PlanFeed::new(HandFinger::all(model.clone()), args.approach_depth)
        .context("--approach-depth")?;
    let (mut control, limits) = build_loop(&args, model)?;
    let gains_file = gains_path(&args, &bus.hand);
    if args.controller == ControllerArg::Adaptive {
        load_initial_gains(&mut control, &gains_file);
    }
    let controller_name = match args.controller {
        ControllerArg::Adaptive => "coupled-adaptive",
        ControllerArg::PassiveDs => "passive-ds",
    };

    let node = Node::start(&bus, "controller", &args.instance)
        .await
        .context("starting the bus node")?;
    let _metrics = args.metrics.serve(&node).await?;
    let keys = node.keys().clone();
    let stop = Arc::new(AtomicBool::new(false));

    // Slots: bus side → loop, loop → publisher / telemetry.
    let (bus_ends, io) = handsync_controller::loop_slots();
    let BusEnds {
        state: state_w,
        plan: plan_w,
        command: cmd_r,
        telemetry: tel_r,
    } = bus_ends;
    let cmd_pub = Arc::new(
        node.publisher::<pb::TorqueCommand>(&keys.joints_command(), Qos::Control)
            .await?,
    );
    let (running, after_state) =
        start_cycles(&args, control, io, cmd_r, cmd_pub, limits, stop.clone())?;

    // Inputs: zenoh callbacks write the slots (writers behind mutexes the loop never touches).
    let plans = Arc::new(Plans::new(feed, plan_w, fit));
    let state_w = Mutex::new(state_w);
    let rejected_states = Arc::new(AtomicU64::new(0));
    let (rejected, p) = (rejected_states.clone(), plans.clone());
    let state_sub = node
        .subscribe::<pb::JointState, _>(&keys.joints_state(), move |m, _| {
            let arrival = handsync_controller::now_ns();
            match convert::state_sample(&m, arrival) {
                Some(s) => {
                    p.on_state(&s);
                    if let Ok(mut w) = state_w.lock() {
                        w.write(s);
                    }
                    after_state(arrival);
                }
                None => {
                    if rejected
                        .fetch_add(1, Ordering::Relaxed)
                        .is_multiple_of(1000)
                    {
                        tracing::warn!("joint state without header/sequence rejected");
                    }
                }
            }
        })
        .await?;
    let p = plans.clone();
    let _object_sub = node
        .subscribe::<pb::ObjectState, _>(&keys.object_state(), move |m, _| p.on_object(&m))
        .await?;
    let p = plans.clone();
    let _grasp_sub = node
        .subscribe::<pb::GraspPlan, _>(&keys.grasp_plan(), move |m, _| p.on_grasp_plan(&m))
        .await?;
    let p = plans.clone();
    let _goal_sub = node
        .subscribe::<pb::TaskGoal, _>(&keys.task_goal(), move |m, _| p.on_task_goal(&m))
        .await?;

    // Telemetry and status (non-real-time, tokio).
    let tel_pub = node
        .publisher::<pb::ControllerTelemetry>(&keys.controller_telemetry(), Qos::Stream)
        .await?;
    let (health_tx, mut health_rx) = tokio::sync::mpsc::channel(16);
    let telemetry_task = tokio::spawn(telemetry::run(
        tel_pub,
        tel_r,
        telemetry::Settings {
            rate_hz: args.telemetry_hz,
            status_every_s: args.status_every,
            controller: controller_name,
            adaptation: match args.controller {
                ControllerArg::Adaptive => args.adaptation.form().name(),
                ControllerArg::PassiveDs => "",
            },
            kappa_star: match args.controller {
                ControllerArg::Adaptive => AdaptationParams::default().kappa_star.to_vec(),
                ControllerArg::PassiveDs => vec![],
            },
        },
        health_tx,
    ));
    tracing::info!(
        controller = controller_name,
        trigger = ?args.trigger,
        rate_hz = args.rate_hz,
        "handsync-controller running"
    );

    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            Some((state, detail)) = health_rx.recv() => node.set_state(state, &detail),
        }
    }
    tracing::info!(attractors_projected = plans.projected(), "stopping");
    telemetry_task.abort();
    stop.store(true, Ordering::Release);
    let rejected_states = rejected_states.load(Ordering::Relaxed);
    match running {
        Running::Threads {
            loop_thread,
            publisher,
        } => {
            loop_thread.thread().unpark();
            let control = loop_thread
                .join()
                .map_err(|_| anyhow::anyhow!("control loop thread panicked"))?;
            publisher.thread().unpark();
            let _ = publisher.join();
            finish(&args, &control, &gains_file, rejected_states, 0);
        }
        Running::Callback { control, watchdog } => {
            let _ = state_sub.undeclare().await;
            let _ = watchdog.join();
            let skipped = control.skipped();
            control.with_loop(|c| finish(&args, c, &gains_file, rejected_states, skipped));
        }
    }
    node.stop().await?;
    Ok(())
}
