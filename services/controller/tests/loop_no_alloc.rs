//! The service's per-cycle function allocates nothing: slot read → watchdog → controller step
//! → command slot write (+ unpark of the publisher) → deadline accounting → telemetry slot
//! write, N times after warm-up, on the real Allegro model, through handsync-bus's wait-free
//! slots, counted by a per-thread counting global allocator. The pinv IK path; the QP path
//! allocates once per clarabel solve inside clarabel (pinned in tests/no_alloc.rs), which this
//! test also pins for the loop so that the figure cannot drift unnoticed.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;
use std::time::Instant;

use handsync_bus::{SlotReader, SlotWriter, latest_slot};
use handsync_controller::{
    AdaptiveFinger, AnyFingerController, CommandOut, ControlLoop, CoupledDs, FingerJacobian,
    FingerKinematics, HandConfig, HandController, IkPath, JointLimits, JointVector, LoopConfig,
    LoopIo, LoopMode, LoopTelemetry, NoGravity, ObjectSample, PassiveDsFinger, PassiveDsParams,
    PlanInput, QpWeights, StateSample, TaskVector, Trigger,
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

struct HandFinger {
    model: Arc<HandModel>,
    finger: Finger,
}

impl FingerKinematics for HandFinger {
    fn position(&self, q: &JointVector) -> TaskVector {
        self.model.fingertip_position(self.finger, q)
    }
    fn jacobian(&self, q: &JointVector) -> FingerJacobian {
        self.model.fingertip_jacobian(self.finger, q)
    }
    fn joint_limits(&self) -> JointLimits {
        self.model.joint_limits(self.finger)
    }
}

/// The loop's slot ends, as the service wires them (plus the bus-side writers, driven here).
struct Io {
    state: SlotReader<StateSample>,
    object: SlotReader<ObjectSample>,
    plan: SlotReader<PlanInput>,
    command: SlotWriter<CommandOut>,
    telemetry: SlotWriter<LoopTelemetry>,
    publisher: std::thread::Thread,
}

impl LoopIo for Io {
    fn read_state(&mut self) -> (StateSample, bool) {
        self.state.read()
    }
    fn read_object(&mut self) -> ObjectSample {
        self.object.read().0
    }
    fn read_plan(&mut self) -> PlanInput {
        self.plan.read().0
    }
    fn write_command(&mut self, c: &CommandOut) {
        self.command.write(*c);
        self.publisher.unpark();
    }
    fn write_telemetry(&mut self, t: &LoopTelemetry) {
        self.telemetry.write(*t);
    }
}

fn now_ns(epoch: Instant) -> u64 {
    epoch.elapsed().as_nanos() as u64
}

fn pose() -> [f64; 16] {
    let mut q = [0.0; 16];
    for i in 0..3 {
        q[i * 4..i * 4 + 4].copy_from_slice(&[0.0, 0.4, 0.4, 0.3]);
    }
    q[12..16].copy_from_slice(&[0.9, 0.3, 0.3, 0.3]);
    q
}

/// Runs `warm_up` then `cycles` cycles (state trigger: a new state before each cycle, moved
/// by a crude joint plant) and returns (allocations during `cycles`, final telemetry).
fn count(
    fingers: [AnyFingerController; 4],
    warm_up: usize,
    cycles: usize,
) -> (usize, LoopTelemetry) {
    let model = Arc::new(HandModel::allegro_left());
    let kin = Finger::ALL.map(|finger| HandFinger {
        model: model.clone(),
        finger,
    });
    let hand = HandController::new(
        kin,
        fingers,
        CoupledDs::default(),
        NoGravity,
        HandConfig::default(),
    )
    .unwrap();
    let mut control = ControlLoop::new(
        hand,
        LoopConfig {
            period_ns: 1_000_000,
            stale_periods: 5,
            trigger: Trigger::State,
            approach_depth: 0.01,
        },
    )
    .unwrap();
    let (mut state_w, state_r) = latest_slot(StateSample::NONE);
    let (mut object_w, object_r) = latest_slot(ObjectSample::default());
    let (_plan_w, plan_r) = latest_slot(PlanInput::NONE);
    let (cmd_w, mut cmd_r) = latest_slot(CommandOut::IDLE);
    let (tel_w, mut tel_r) = latest_slot(LoopTelemetry::default());
    let mut io = Io {
        state: state_r,
        object: object_r,
        plan: plan_r,
        command: cmd_w,
        telemetry: tel_w,
        publisher: std::thread::current(),
    };
    let epoch = Instant::now();
    let clock = move || now_ns(epoch);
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
    object_w.write(ObjectSample {
        position: c,
        valid: true,
    });
    let mut seq = 0;
    let mut run = |n: usize, q: &mut [f64; 16], qd: &mut [f64; 16]| {
        for _ in 0..n {
            seq += 1;
            let now = clock();
            state_w.write(StateSample {
                q: *q,
                qd: *qd,
                sequence: seq,
                stamp_ns: seq * 1_000_000,
                arrival_ns: now,
            });
            control.cycle(now, &clock, &mut io);
            let (cmd, fresh) = cmd_r.read();
            assert!(fresh && cmd.state_sequence == seq);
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
    (n, tel_r.read().0)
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

#[test]
fn pinv_loop_cycle_allocates_nothing() {
    let fingers = std::array::from_fn(|_| {
        AnyFingerController::Adaptive(slow_adaptive(IkPath::PseudoInverse(Default::default())))
    });
    let (n, t) = count(fingers, 200, 3_000);
    assert_eq!(
        t.mode,
        LoopMode::Active,
        "the loop really ran the controller"
    );
    assert_eq!(t.steps, 3_200);
    assert_eq!(n, 0, "allocations in 3000 cycles");
}

#[test]
fn passive_ds_loop_cycle_allocates_nothing() {
    let fingers = std::array::from_fn(|_| {
        AnyFingerController::PassiveDs(PassiveDsFinger::new(PassiveDsParams::default()).unwrap())
    });
    let (n, t) = count(fingers, 200, 3_000);
    assert_eq!(t.mode, LoopMode::Active);
    assert_eq!(n, 0);
}

/// The QP path: exactly one allocation per clarabel solve (4 per cycle), nothing else.
#[test]
fn qp_loop_cycle_allocates_only_inside_clarabel() {
    let fingers = std::array::from_fn(|_| {
        AnyFingerController::Adaptive(slow_adaptive(
            IkPath::condensed_qp(QpWeights::default(), 1e-3).unwrap(),
        ))
    });
    let cycles = 300;
    let (n, t) = count(fingers, 50, cycles);
    assert_eq!(t.mode, LoopMode::Active);
    assert_eq!(n, 4 * cycles);
}
