//! The service's own real-time code allocates nothing per cycle: the library's `RtThread`
//! (what the binary's loop thread runs: wait for the state → slot reads → watchdog →
//! controller step → command slot write + unpark of the publisher → deadline accounting →
//! telemetry slot write) and its `CallbackLoop` (the `--trigger callback` path the zenoh
//! thread runs), each state handed first to the `PlanFeed` as the service's state callback does, N times after warm-up, on the real Allegro model through handsync-bus's
//! wait-free slots, counted by a per-thread counting global allocator. The pinv IK path; the QP
//! path allocates once per clarabel solve inside clarabel (pinned in tests/no_alloc.rs), which
//! this test also pins for the loop so that the figure cannot drift unnoticed.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;

use handsync_controller::{
    AdaptiveFinger, AnyFingerController, CallbackLoop, ControlLoop, CoupledDs, DampedLeastSquares,
    HandConfig, HandController, HandFinger, IkPath, JointVector, LoopConfig, LoopMode,
    LoopTelemetry, NoGravity, ObjectSample, PassiveDsFinger, PassiveDsParams, PlanFeed, QpWeights,
    RtThread, StateSample, Trigger, loop_slots, now_ns,
};
use handsync_hand::{Finger, HandModel};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

fn pose() -> [f64; 16] {
    let mut q = [0.0; 16];
    for i in 0..3 {
        q[i * 4..i * 4 + 4].copy_from_slice(&[0.0, 0.4, 0.4, 0.3]);
    }
    q[12..16].copy_from_slice(&[0.9, 0.3, 0.3, 0.3]);
    q
}

type Loop = ControlLoop<HandFinger, AnyFingerController, NoGravity>;

/// The service's loop on the Allegro model: 1 kHz, stale after 5 periods.
fn control_loop(fingers: [AnyFingerController; 4], trigger: Trigger) -> Loop {
    let hand = HandController::new(
        HandFinger::all(Arc::new(HandModel::allegro_left())),
        fingers,
        CoupledDs::default(),
        NoGravity,
        HandConfig::default(),
    )
    .unwrap();
    ControlLoop::new(
        hand,
        LoopConfig {
            period_ns: 1_000_000,
            stale_periods: 5,
            trigger,
        },
    )
    .unwrap()
}

/// Which of the service's release paths runs the cycles.
#[derive(Clone, Copy, PartialEq)]
enum Path {
    /// `RtThread::iterate` (state trigger, woken by `unpark`).
    LoopThread,
    /// `CallbackLoop::on_state` (callback trigger).
    Callback,
}

/// Runs `warm_up` then `cycles` cycles (a new state before each, moved by a crude joint
/// plant) through `path` and returns (allocations during `cycles`, final telemetry).
fn count(
    fingers: [AnyFingerController; 4],
    warm_up: usize,
    cycles: usize,
    path: Path,
) -> (usize, LoopTelemetry) {
    let model = Arc::new(HandModel::allegro_left());
    let control = control_loop(
        fingers,
        match path {
            Path::LoopThread => Trigger::State,
            Path::Callback => Trigger::Callback,
        },
    );
    let (mut bus, mut io) = loop_slots();
    // The loop "wakes the publisher" (this thread): the unpark token it leaves is consumed by
    // the next iterate's park, as the bus callback's would be.
    let me = std::thread::current();
    io.wake_after_command(me.clone());
    let mut q = pose();
    let mut qd = [0.0; 16];
    // Object centre = mean fingertip (the built-in approach needs one).
    let mut c = [0.0; 3];
    for f in Finger::ALL {
        let x = model.fingertip_position(
            f,
            &JointVector::from_column_slice(&q[f.index() * 4..f.index() * 4 + 4]),
        );
        for k in 0..3 {
            c[k] += x[k] / 4.0;
        }
    }
    let mut feed = PlanFeed::new(HandFinger::all(model.clone()), 0.01).unwrap();
    let none = feed
        .on_object(&ObjectSample {
            position: c,
            valid: true,
        })
        .unwrap();
    assert!(none.is_none(), "no approach before a joint state");
    enum Runner {
        Thread(
            RtThread<HandFinger, AnyFingerController, NoGravity>,
            handsync_bus::SlotReader<handsync_controller::CommandOut>,
        ),
        Callback(CallbackLoop<HandFinger, AnyFingerController, NoGravity>),
    }
    // The callback loop owns the command slot's reader and hands each command back itself.
    let mut runner = match path {
        Path::LoopThread => Runner::Thread(RtThread::new(control, io, false), bus.command),
        Path::Callback => Runner::Callback(CallbackLoop::new(control, io, bus.command)),
    };
    let mut seq = 0;
    let mut run = |n: usize, q: &mut [f64; 16], qd: &mut [f64; 16]| {
        for _ in 0..n {
            seq += 1;
            let now = now_ns();
            let state = StateSample {
                q: *q,
                qd: *qd,
                sequence: seq,
                stamp_ns: seq * 1_000_000,
                arrival_ns: now,
            };
            if let Some(plan) = feed.on_state(&state).unwrap() {
                bus.plan.write(plan);
            }
            bus.state.write(state);
            let cmd = match &mut runner {
                Runner::Thread(rt, commands) => {
                    me.unpark();
                    rt.iterate();
                    let (cmd, fresh) = commands.read();
                    assert!(fresh);
                    cmd
                }
                Runner::Callback(cb) => cb.on_state(now).expect("a command per new state"),
            };
            assert_eq!(cmd.state_sequence, seq);
            for k in 0..16 {
                qd[k] += (20.0 * cmd.torque[k] - 2.0 * qd[k]) * 1e-3;
                q[k] += qd[k] * 1e-3;
            }
        }
    };
    run(warm_up, &mut q, &mut qd);
    let before = allocations();
    run(cycles, &mut q, &mut qd);
    let n = allocations() - before;
    (n, bus.telemetry.read().0)
}

/// An adaptive finger with Λ = 0.05: the default rate (tuned for the simulated hand's damped
/// joints) drives this test's undamped toy plant unstable within 3 000 cycles, and a diverged
/// cycle would not exercise the normal path whose allocations are counted.
fn slow_adaptive(ik: IkPath) -> AdaptiveFinger {
    let params = handsync_controller::AdaptationParams {
        lambda_zeta: [0.05; 4],
        lambda_r: [0.05; 4],
        ..Default::default()
    };
    let law = handsync_controller::AdaptiveLaw::new(
        handsync_controller::ReferenceModel::default(),
        params,
        handsync_controller::AdaptiveGains::default(),
    )
    .unwrap();
    AdaptiveFinger::new(law, ik)
}

/// The pinv path with its posture term on (`--posture-gain 1`): the term's null-space
/// arithmetic runs every cycle too.
fn pinv_fingers() -> [AnyFingerController; 4] {
    std::array::from_fn(|_| {
        let ik = DampedLeastSquares::default()
            .with_posture_gain(1.0)
            .unwrap();
        AnyFingerController::Adaptive(slow_adaptive(IkPath::PseudoInverse(ik)))
    })
}

#[test]
fn pinv_loop_thread_allocates_nothing() {
    let (n, t) = count(pinv_fingers(), 200, 3_000, Path::LoopThread);
    assert_eq!(
        t.mode,
        LoopMode::Active,
        "the loop really ran the controller"
    );
    assert_eq!(t.steps, 3_200);
    assert_eq!(n, 0, "allocations in 3000 cycles");
}

#[test]
fn pinv_callback_path_allocates_nothing() {
    let (n, t) = count(pinv_fingers(), 200, 3_000, Path::Callback);
    assert_eq!(t.mode, LoopMode::Active);
    assert_eq!(t.steps, 3_200);
    assert_eq!(n, 0, "allocations in 3000 cycles");
}

#[test]
fn passive_ds_loop_thread_allocates_nothing() {
    let fingers = std::array::from_fn(|_| {
        AnyFingerController::PassiveDs(PassiveDsFinger::new(PassiveDsParams::default()).unwrap())
    });
    let (n, t) = count(fingers, 200, 3_000, Path::LoopThread);
    assert_eq!(t.mode, LoopMode::Active);
    assert_eq!(n, 0);
}

/// The QP path: exactly one allocation per clarabel solve (4 per cycle), nothing else.
#[test]
fn qp_loop_thread_allocates_only_inside_clarabel() {
    let fingers = std::array::from_fn(|_| {
        AnyFingerController::Adaptive(slow_adaptive(
            IkPath::condensed_qp(QpWeights::default(), 1e-3).unwrap(),
        ))
    });
    let cycles = 300;
    let (n, t) = count(fingers, 50, cycles, Path::LoopThread);
    assert_eq!(t.mode, LoopMode::Active);
    assert_eq!(n, 4 * cycles);
}

/// The callback path's watchdog: with no state for 5 periods the loop stops commanding
/// torque (SAFE_STOP, zero torque) from the watchdog's tick, and a new state resumes it.
#[test]
fn callback_watchdog_stops_safely_when_states_stop() {
    let control = control_loop(pinv_fingers(), Trigger::Callback);
    let (mut bus, io) = loop_slots();
    let cb = CallbackLoop::new(control, io, bus.command);
    // Before any state: the watchdog's cycle finds none and commands idle (zero torque).
    now_ns();
    std::thread::sleep(std::time::Duration::from_millis(2));
    let idle = cb.on_watchdog_tick().expect("no cycle ran yet");
    assert_eq!(idle.mode, LoopMode::Idle);
    let q = pose();
    bus.state.write(StateSample {
        q,
        qd: [0.0; 16],
        sequence: 1,
        stamp_ns: 1_000_000,
        arrival_ns: now_ns(),
    });
    cb.on_state(now_ns()).expect("a command for the state");
    // Within one period the watchdog leaves the loop alone.
    assert!(cb.on_watchdog_tick().is_none());
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(2);
    let stop = loop {
        std::thread::sleep(std::time::Duration::from_millis(1));
        if let Some(c) = cb.on_watchdog_tick()
            && c.mode == LoopMode::SafeStop
        {
            break c;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "no SAFE_STOP within 2 s"
        );
    };
    assert!(stop.torque.iter().all(|t| *t == 0.0), "{:?}", stop.torque);
    assert_eq!(cb.skipped(), 0);
    assert!(cb.with_loop(|c| c.telemetry().stale_events) >= 1);
}
