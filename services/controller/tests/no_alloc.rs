//! The per-cycle path allocates nothing: a counting global allocator (per thread, so parallel
//! tests do not disturb each other) around N `step`s after warm-up, for both IK paths and the
//! Passive-DS baseline.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use common::chain::SpatialChain;
use handsync_controller::{
    AdaptiveFinger, AnyFingerController, AttractorSequence, CoupledDs, FingerController,
    FingerKinematics, HAND_JOINTS, HandConfig, HandController, IkPath, JointVector, NoGravity,
    PassiveDsFinger, PassiveDsParams, QpWeights, ReferenceModel, TaskVector,
};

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

const DT: f64 = 1e-3;

fn plan(chains: &[SpatialChain; 4]) -> AttractorSequence<4> {
    let a: [TaskVector; 4] =
        std::array::from_fn(|i| chains[i].position(&JointVector::new(0.0, 0.3, 0.3, 0.3)));
    let b: [TaskVector; 4] =
        std::array::from_fn(|i| chains[i].position(&JointVector::new(0.1, 0.8, 0.6, 0.5)));
    AttractorSequence::new(&[a, b, a], 0.0).unwrap()
}

/// Steps a hand with a crude joint-space plant (q̈ = 100 τ − 5 q̇) so inputs change each cycle.
fn count_step_allocations<C: FingerController>(
    fingers: [C; 4],
    warm_up: usize,
    steps: usize,
) -> usize {
    let chains = SpatialChain::hand();
    let mut hand = HandController::new(
        chains,
        fingers,
        CoupledDs::default(),
        NoGravity,
        HandConfig::default(),
    )
    .unwrap();
    hand.set_plan(plan(&chains));
    let mut q = [0.0; HAND_JOINTS];
    for i in 0..4 {
        q[i * 4..i * 4 + 4].copy_from_slice(&[0.0, 0.3, 0.3, 0.3]);
    }
    let mut qd = [0.0; HAND_JOINTS];
    let mut tau = [0.0; HAND_JOINTS];
    hand.start(&q, &qd).unwrap();
    let mut run = |n: usize, q: &mut [f64; HAND_JOINTS], qd: &mut [f64; HAND_JOINTS]| {
        for _ in 0..n {
            hand.step(q, qd, DT, &mut tau).unwrap();
            for k in 0..HAND_JOINTS {
                qd[k] += (100.0 * tau[k] - 5.0 * qd[k]) * DT;
                q[k] += qd[k] * DT;
            }
            std::hint::black_box(hand.telemetry());
        }
    };
    run(warm_up, &mut q, &mut qd);
    let before = allocations();
    run(steps, &mut q, &mut qd);
    allocations() - before
}

#[test]
fn pinv_path_allocates_nothing() {
    let fingers = std::array::from_fn(|_| {
        AdaptiveFinger::with_defaults(IkPath::PseudoInverse(Default::default())).unwrap()
    });
    assert_eq!(count_step_allocations(fingers, 100, 2_000), 0);
}

/// The QP path: this crate allocates nothing, but clarabel 0.11.1 allocates exactly once per
/// `solve()` inside its internal timers (src/timers/timers.rs: `info.reset` calls
/// `reset_timer("solve")`, which clears the nested sub-timer maps; the next `timeit!` of the
/// interior-point loop re-inserts into a fresh `HashMap`, allocating). The timers cannot be
/// switched off through clarabel's API. This test pins that count: one per QP solve (four per
/// hand step), and `clarabel_solve_allocates_once` shows clarabel alone does the same.
#[test]
fn qp_path_allocates_only_inside_clarabel_timers() {
    let model = ReferenceModel::default();
    let fingers = std::array::from_fn(|_| {
        AdaptiveFinger::with_defaults(IkPath::qp(&model, QpWeights::default(), DT).unwrap())
            .unwrap()
    });
    let steps = 300;
    assert_eq!(count_step_allocations(fingers, 50, steps), 4 * steps);
}

/// The condensed QP path: likewise one clarabel-internal allocation per solve.
#[test]
fn condensed_qp_path_allocates_only_inside_clarabel_timers() {
    let fingers = std::array::from_fn(|_| {
        AdaptiveFinger::with_defaults(IkPath::condensed_qp(QpWeights::default(), DT).unwrap())
            .unwrap()
    });
    let steps = 300;
    assert_eq!(count_step_allocations(fingers, 50, steps), 4 * steps);
}

/// A bare clarabel QP (no code of this crate), solved repeatedly: one allocation per solve.
#[test]
fn clarabel_solve_allocates_once() {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
    let p = CscMatrix::new(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]);
    let a = CscMatrix::new(2, 2, vec![0, 1, 2], vec![0, 1], vec![1.0, 1.0]);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(
        &p,
        &[1.0, -1.0],
        &a,
        &[1.0, 1.0],
        &[SupportedConeT::NonnegativeConeT(2)],
        settings,
    )
    .unwrap();
    for _ in 0..5 {
        solver.solve();
    }
    let before = allocations();
    for _ in 0..100 {
        solver.solve();
    }
    assert_eq!(allocations() - before, 100);
}

#[test]
fn passive_ds_path_allocates_nothing() {
    let fingers = std::array::from_fn(|_| {
        AnyFingerController::PassiveDs(PassiveDsFinger::new(PassiveDsParams::default()).unwrap())
    });
    assert_eq!(count_step_allocations(fingers, 100, 2_000), 0);
}

/// The counter itself works (the test above could not pass vacuously).
#[test]
fn counter_counts() {
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 64]);
    drop(v);
    assert!(allocations() > before);
}
