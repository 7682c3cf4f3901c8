//! Compute time of one control cycle (`HandController::step`, four fingers, Algorithm 1) with
//! each IK path and with Passive-DS. Times 100k cycles each and prints p50 / p99 / p99.9 / max.
//! Run: `cargo bench -p handsync-controller` (optionally `-- <cycles>`).
//!
//! The fingers are the SYNTHETIC test chain of tests/common/chain.rs. Adaptive paths close
//! the loop with ideal joint tracking (q ← q' of ζ^d) so the IK always sees a moving, realistic
//! state; Passive-DS drives a crude joint plant q̈ = 100 τ − 5 q̇. The plan alternates between
//! two hand poses so the fingers keep moving for the whole run.

#[path = "../tests/common/chain.rs"]
mod chain;

use std::time::Instant;

use chain::SpatialChain;
use handsync_controller::{
    AdaptiveFinger, AnyFingerController, AttractorSequence, CoupledDs, FingerController,
    FingerKinematics, HAND_JOINTS, HandConfig, HandController, IkPath, JointVector, NoGravity,
    PassiveDsFinger, PassiveDsParams, QpWeights, ReferenceModel, TaskVector,
};

const DT: f64 = 1e-3;

fn plan(chains: &[SpatialChain; 4]) -> AttractorSequence<4> {
    let a: [TaskVector; 4] =
        std::array::from_fn(|i| chains[i].position(&JointVector::new(0.0, 0.3, 0.3, 0.3)));
    let b: [TaskVector; 4] =
        std::array::from_fn(|i| chains[i].position(&JointVector::new(0.1, 0.8, 0.6, 0.5)));
    let waypoints: Vec<[TaskVector; 4]> =
        (0..400).map(|k| if k % 2 == 0 { a } else { b }).collect();
    AttractorSequence::new(&waypoints, 0.0).expect("valid plan")
}

enum Drive {
    IdealTracking,
    CrudePlant,
}

fn time_cycles<C: FingerController>(
    mut hand: HandController<SpatialChain, C>,
    cycles: usize,
    drive: Drive,
    next_q: impl Fn(&HandController<SpatialChain, C>, &mut [f64; HAND_JOINTS], &mut [f64; HAND_JOINTS]),
) -> Vec<f64> {
    let mut q = [0.0; HAND_JOINTS];
    for i in 0..4 {
        q[i * 4..i * 4 + 4].copy_from_slice(&[0.0, 0.3, 0.3, 0.3]);
    }
    let mut qd = [0.0; HAND_JOINTS];
    let mut tau = [0.0; HAND_JOINTS];
    hand.start(&q, &qd).expect("start");
    let mut times = Vec::with_capacity(cycles);
    for k in 0..cycles + 1000 {
        let t0 = Instant::now();
        let rep = hand.step(&q, &qd, DT, &mut tau);
        let elapsed = t0.elapsed().as_secs_f64() * 1e6;
        std::hint::black_box(&rep);
        if k >= 1000 {
            times.push(elapsed);
        }
        match drive {
            Drive::IdealTracking => next_q(&hand, &mut q, &mut qd),
            Drive::CrudePlant => {
                for j in 0..HAND_JOINTS {
                    qd[j] += (100.0 * tau[j] - 5.0 * qd[j]) * DT;
                    q[j] += qd[j] * DT;
                }
            }
        }
    }
    times
}

fn report(name: &str, mut t: Vec<f64>) {
    t.sort_by(|a, b| a.total_cmp(b));
    let pct = |p: f64| t[((t.len() as f64 - 1.0) * p).round() as usize];
    println!(
        "{name:<28} cycles {:>7}  p50 {:>8.2} µs  p99 {:>8.2} µs  p99.9 {:>8.2} µs  max {:>8.2} µs",
        t.len(),
        pct(0.5),
        pct(0.99),
        pct(0.999),
        t[t.len() - 1]
    );
}

fn adaptive_hand(ik: impl Fn() -> IkPath) -> HandController<SpatialChain, AdaptiveFinger> {
    let chains = SpatialChain::hand();
    let fingers = std::array::from_fn(|_| AdaptiveFinger::with_defaults(ik()).expect("finger"));
    let mut hand = HandController::new(
        chains,
        fingers,
        CoupledDs::default(),
        NoGravity,
        HandConfig::default(),
    )
    .expect("hand");
    hand.set_plan(plan(&chains));
    hand
}

thread_local! {
    static QP_ITERATIONS: std::cell::Cell<(u64, u64)> = const { std::cell::Cell::new((0, 0)) };
}

fn ideal(
    h: &HandController<SpatialChain, AdaptiveFinger>,
    q: &mut [f64; HAND_JOINTS],
    qd: &mut [f64; HAND_JOINTS],
) {
    for (i, f) in h.fingers().iter().enumerate() {
        let iterations = match f.ik() {
            IkPath::Qp(qp) => Some(qp.last_iterations()),
            IkPath::CondensedQp(qp) => Some(qp.last_iterations()),
            IkPath::PseudoInverse(_) => None,
        };
        if let Some(it) = iterations {
            QP_ITERATIONS.with(|c| {
                let (n, s) = c.get();
                c.set((n + 1, s + it as u64));
            });
        }
        let z = f.last_regulation().zeta_desired;
        for j in 0..4 {
            q[i * 4 + j] = z[j];
            qd[i * 4 + j] = z[4 + j];
        }
    }
}

fn main() {
    let cycles: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(100_000);
    println!("handsync-controller: compute per control cycle (4 fingers, HandController::step)");

    let hand = adaptive_hand(|| IkPath::PseudoInverse(Default::default()));
    report(
        "adaptive + pinv (DLS)",
        time_cycles(hand, cycles, Drive::IdealTracking, ideal),
    );

    let model = ReferenceModel::default();
    let hand = adaptive_hand(|| IkPath::qp(&model, QpWeights::default(), DT).expect("qp"));
    let t = time_cycles(hand, cycles, Drive::IdealTracking, ideal);
    report("adaptive + QP (Eq. 23)", t);
    let (n, s) = QP_ITERATIONS.with(|c| c.get());
    println!(
        "  QP: {n} solves, mean {:.1} interior-point iterations",
        s as f64 / n.max(1) as f64
    );

    let hand = adaptive_hand(|| IkPath::condensed_qp(QpWeights::default(), DT).expect("qp"));
    QP_ITERATIONS.with(|c| c.set((0, 0)));
    let t = time_cycles(hand, cycles, Drive::IdealTracking, ideal);
    report("adaptive + condensed QP", t);
    let (n, s) = QP_ITERATIONS.with(|c| c.get());
    println!(
        "  condensed QP: {n} solves, mean {:.1} interior-point iterations",
        s as f64 / n.max(1) as f64
    );

    let chains = SpatialChain::hand();
    let fingers = std::array::from_fn(|_| {
        AnyFingerController::PassiveDs(
            PassiveDsFinger::new(PassiveDsParams::default()).expect("pds"),
        )
    });
    let mut hand = HandController::new(
        chains,
        fingers,
        CoupledDs::default(),
        NoGravity,
        HandConfig::default(),
    )
    .expect("hand");
    hand.set_plan(plan(&chains));
    report(
        "passive-DS",
        time_cycles(hand, cycles, Drive::CrudePlant, |_, _, _| {}),
    );
}
