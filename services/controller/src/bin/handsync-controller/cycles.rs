//! What releases the cycles: the loop thread and the command publisher thread (`--trigger
//! state|timer`), or the bus thread itself with a watchdog thread beside it (`--trigger
//! callback`).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use handsync_controller::{
    AnyFingerController, CallbackLoop, HAND_JOINTS, HandFinger, NoGravity, RtThread, Trigger,
};
use handsync_proto::v1 as pb;

use crate::args::Args;
use crate::{Loop, publisher};

/// What the joint-state callback does after writing the state slot, given the state's arrival
/// on the loop clock.
pub type AfterState = Box<dyn Fn(u64) + Send + Sync>;

/// How the cycles are released, and what to join at the end.
pub enum Running {
    /// State or timer trigger: the loop thread and the command publisher thread.
    Threads {
        loop_thread: std::thread::JoinHandle<Loop>,
        publisher: std::thread::JoinHandle<()>,
    },
    /// Callback trigger: cycles in the bus thread, the watchdog thread beside it.
    Callback {
        control: Arc<CallbackLoop<HandFinger, AnyFingerController, NoGravity>>,
        watchdog: std::thread::JoinHandle<()>,
    },
}

/// Spawns `f` on a thread named `name`, set up real-time first (SCHED_FIFO at `priority`,
/// pinned to `cpu`, where permitted; what failed is logged).
fn spawn_real_time<T: Send + 'static>(
    name: &str,
    priority: i32,
    cpu: Option<usize>,
    f: impl FnOnce() -> T + Send + 'static,
) -> std::io::Result<std::thread::JoinHandle<T>> {
    std::thread::Builder::new()
        .name(name.into())
        .spawn(move || {
            report_thread_setup(
                handsync_controller::configure_current_thread(priority, cpu),
                priority,
                cpu,
            );
            f()
        })
}

fn report_thread_setup(setup: handsync_controller::ThreadSetup, priority: i32, cpu: Option<usize>) {
    match setup.fifo {
        Some(Ok(())) => tracing::info!(priority, "loop thread runs SCHED_FIFO"),
        Some(Err(e)) => tracing::warn!(
            priority,
            "SCHED_FIFO not permitted ({e}); the loop runs with the default scheduler \
             (grant CAP_SYS_NICE or an rtprio limit for real-time priority)"
        ),
        None => {}
    }
    match setup.pinned {
        Some(Ok(())) => tracing::info!(cpu, "loop thread pinned"),
        Some(Err(e)) => {
            tracing::warn!(cpu, "could not pin the loop thread ({e}); it runs unpinned")
        }
        None => {}
    }
}

/// Starts the threads that release cycles; returns them and what the state callback does
/// after writing the state slot (wake the loop thread, or run the cycle and publish).
pub fn start_cycles(
    args: &Args,
    control: Loop,
    mut io: handsync_controller::SlotIo,
    commands: handsync_bus::SlotReader<handsync_controller::CommandOut>,
    command_pub: Arc<handsync_bus::TypedPublisher<pb::TorqueCommand>>,
    limits: [f64; HAND_JOINTS],
    stop: Arc<AtomicBool>,
) -> anyhow::Result<(Running, AfterState)> {
    let (prio, cpu, spin) = (args.rt_priority, args.cpu, args.spin);
    if control.config().trigger == Trigger::Callback {
        let control = Arc::new(CallbackLoop::new(control, io, commands));
        let watchdog = {
            let (control, publisher, stop) = (control.clone(), command_pub.clone(), stop);
            spawn_real_time("ctrl-watchdog", prio, cpu, move || {
                let tick = control.watchdog_tick();
                while !stop.load(Ordering::Acquire) {
                    std::thread::sleep(tick);
                    if let Some(c) = control.on_watchdog_tick() {
                        publisher::publish(&publisher, &c, &limits);
                    }
                }
            })?
        };
        let after_state = {
            let control = control.clone();
            Box::new(move |arrival: u64| {
                if let Some(c) = control.on_state(arrival) {
                    publisher::publish(&command_pub, &c, &limits);
                }
            })
        };
        return Ok((Running::Callback { control, watchdog }, after_state));
    }
    let publisher = {
        let stop = stop.clone();
        std::thread::Builder::new()
            .name("ctrl-publish".into())
            .spawn(move || publisher::run(command_pub, commands, limits, stop, spin))?
    };
    io.wake_after_command(publisher.thread().clone());
    let loop_thread = spawn_real_time("ctrl-loop", prio, cpu, move || {
        RtThread::new(control, io, spin).run(&stop)
    })?;
    let wake = loop_thread.thread().clone();
    let after_state = Box::new(move |_arrival: u64| wake.unpark());
    Ok((
        Running::Threads {
            loop_thread,
            publisher,
        },
        after_state,
    ))
}
