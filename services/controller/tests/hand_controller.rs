//! The hand-level step API: Algorithm 1 for four fingers on the synthetic test chain.

mod common;

use common::chain::SpatialChain;
use handsync_controller::{
    AdaptiveFinger, AnyFingerController, AttractorSequence, ControllerError, CoupledDs,
    FingerKinematics, FingerRole, HAND_JOINTS, HandConfig, HandController, IkPath, JointVector,
    NoGravity, PassiveDsFinger, PassiveDsParams, QpWeights, ReferenceModel, RegulationStatus,
    TaskVector,
};

const DT: f64 = 1e-3;

fn q_rest() -> [f64; HAND_JOINTS] {
    let mut q = [0.0; HAND_JOINTS];
    for i in 0..4 {
        q[i * 4..i * 4 + 4].copy_from_slice(&[0.0, 0.3, 0.3, 0.3]);
    }
    q
}

fn tips(chains: &[SpatialChain; 4], q: &[JointVector; 4]) -> [TaskVector; 4] {
    std::array::from_fn(|i| chains[i].position(&q[i]))
}

/// rest → ready → a second target, waypoints reachable by construction (FK of joint configs).
fn plan(chains: &[SpatialChain; 4]) -> AttractorSequence<4> {
    let rest = [JointVector::new(0.0, 0.3, 0.3, 0.3); 4];
    let ready = [
        JointVector::new(0.1, 0.7, 0.6, 0.5),
        JointVector::new(0.0, 0.8, 0.5, 0.4),
        JointVector::new(-0.1, 0.6, 0.7, 0.5),
        JointVector::new(0.2, 0.5, 0.5, 0.6),
    ];
    let target = [
        JointVector::new(0.0, 0.9, 0.9, 0.7),
        JointVector::new(0.1, 1.0, 0.8, 0.6),
        JointVector::new(0.0, 0.9, 1.0, 0.7),
        JointVector::new(0.3, 0.8, 0.7, 0.8),
    ];
    AttractorSequence::new(
        &[
            tips(chains, &rest),
            tips(chains, &ready),
            tips(chains, &target),
        ],
        0.0,
    )
    .unwrap()
}

#[derive(Clone, Copy)]
enum Ik {
    Pinv,
    Qp,
    Condensed,
}

fn adaptive_hand(ik: Ik) -> HandController<SpatialChain, AdaptiveFinger> {
    let chains = SpatialChain::hand();
    let model = ReferenceModel::default();
    let fingers = std::array::from_fn(|_| {
        let ik = match ik {
            Ik::Qp => IkPath::qp(&model, QpWeights::default(), DT).unwrap(),
            Ik::Condensed => IkPath::condensed_qp(QpWeights::default(), DT).unwrap(),
            Ik::Pinv => IkPath::PseudoInverse(Default::default()),
        };
        AdaptiveFinger::with_defaults(ik).unwrap()
    });
    let mut hand = HandController::new(
        chains,
        fingers,
        CoupledDs::default(),
        NoGravity,
        HandConfig::default(),
    )
    .unwrap();
    hand.set_plan(plan(&chains));
    hand
}

/// Closed loop with ideal joint tracking (q ← q' of ζ^d each cycle): the coordination, IK and
/// plan sequencing bring every fingertip through the plan, synchronised. Returns the cycles
/// until the last segment converged.
fn run_kinematic(
    hand: &mut HandController<SpatialChain, AdaptiveFinger>,
    dt: f64,
    max_steps: usize,
) -> usize {
    let mut q = q_rest();
    let mut qd = [0.0; HAND_JOINTS];
    let mut tau = [0.0; HAND_JOINTS];
    hand.start(&q, &qd).unwrap();
    let mut max_spread: f64 = 0.0;
    let mut advanced = 0;
    for k in 0..max_steps {
        let rep = hand.step(&q, &qd, dt, &mut tau).unwrap();
        advanced += rep.advanced_segment as usize;
        let a = hand.telemetry().alpha;
        let spread =
            a.iter().cloned().fold(f64::MIN, f64::max) - a.iter().cloned().fold(f64::MAX, f64::min);
        if k > 10 {
            max_spread = max_spread.max(spread);
        }
        for (i, f) in hand.fingers().iter().enumerate() {
            let reg = f.last_regulation();
            assert_ne!(reg.status, RegulationStatus::QpFallback);
            for j in 0..4 {
                q[i * 4 + j] = reg.zeta_desired[j];
                qd[i * 4 + j] = reg.zeta_desired[4 + j];
            }
        }
        assert!(
            tau.iter()
                .zip(&HandConfig::default().torque_limit)
                .all(|(t, l)| t.abs() <= *l)
        );
        if rep.converged && hand.plan().unwrap().is_last() {
            assert_eq!(advanced, hand.plan().unwrap().len() - 1);
            let t = hand.telemetry();
            for i in 0..4 {
                assert!(
                    t.task_error[i] < 2e-3,
                    "finger {i}: task error {} m",
                    t.task_error[i]
                );
            }
            // Synchronised: the fingers' relative distances stay close throughout.
            assert!(max_spread < 0.1, "largest α spread {max_spread}");
            return k + 1;
        }
    }
    let t = hand.telemetry();
    panic!(
        "not converged: segment {} α {:?} task error {:?}",
        t.segment, t.alpha, t.task_error
    );
}

#[test]
fn kinematic_loop_pinv_reaches_every_target() {
    let mut hand = adaptive_hand(Ik::Pinv);
    let steps = run_kinematic(&mut hand, 5e-3, 10_000);
    eprintln!("pinv: plan done after {steps} cycles at 200 Hz");
}

/// The QP path on the first segment only (clarabel's generic code runs unoptimised in debug
/// test builds, so this test keeps the number of solves small).
#[test]
fn kinematic_loop_qp_reaches_the_first_target() {
    for ik in [Ik::Qp, Ik::Condensed] {
        let mut hand = adaptive_hand(ik);
        let chains = SpatialChain::hand();
        let full = plan(&chains);
        hand.set_plan(AttractorSequence::single(*full.pairs(), 0.0).unwrap());
        let steps = run_kinematic(&mut hand, 1e-2, 2_000);
        eprintln!("qp: segment done after {steps} cycles at 100 Hz");
    }
}

/// The condensed QP on the whole plan at 200 Hz (it is cheap enough for the debug build).
#[test]
fn kinematic_loop_condensed_qp_reaches_every_target() {
    let mut hand = adaptive_hand(Ik::Condensed);
    let steps = run_kinematic(&mut hand, 5e-3, 10_000);
    eprintln!("condensed qp: plan done after {steps} cycles at 200 Hz");
}

#[test]
fn invalid_inputs_are_refused_with_safe_stop_output() {
    let mut hand = adaptive_hand(Ik::Pinv);
    let q = q_rest();
    let mut qd = [0.1; HAND_JOINTS];
    let mut tau = [9.0; HAND_JOINTS];
    assert!(matches!(
        hand.step(&q, &qd, DT, &mut tau),
        Err(ControllerError::Lifecycle(_))
    ));
    hand.start(&q, &qd).unwrap();
    let mut bad = q;
    bad[5] = f64::NAN;
    assert!(matches!(
        hand.step(&bad, &qd, DT, &mut tau),
        Err(ControllerError::NonFinite(_))
    ));
    assert!(
        tau.iter().all(|t| (*t + 0.05 * 0.1).abs() < 1e-15),
        "safe-stop torque −c q̇"
    );
    assert!(hand.telemetry().safe_stop);
    assert!(hand.step(&q, &qd, 0.0, &mut tau).is_err());
    assert!(hand.step(&q, &qd, f64::INFINITY, &mut tau).is_err());
    qd[0] = f64::NAN;
    hand.safe_stop(&qd, &mut tau);
    assert_eq!(tau[0], 0.0);
    hand.stop();
    qd[0] = 0.0;
    assert!(hand.step(&q, &qd, DT, &mut tau).is_err());
}

#[test]
fn torques_are_clamped_to_limits() {
    let chains = SpatialChain::hand();
    let fingers = std::array::from_fn(|_| {
        AnyFingerController::PassiveDs(
            PassiveDsFinger::new(PassiveDsParams {
                lambda1: 1e4,
                lambda_perp: [1e4, 1e4],
            })
            .unwrap(),
        )
    });
    let config = HandConfig {
        torque_limit: [0.2; HAND_JOINTS],
        ..HandConfig::default()
    };
    let mut hand =
        HandController::new(chains, fingers, CoupledDs::default(), NoGravity, config).unwrap();
    hand.set_plan(plan(&chains));
    let q = q_rest();
    let qd = [2.0; HAND_JOINTS];
    let mut tau = [0.0; HAND_JOINTS];
    hand.start(&q, &qd).unwrap();
    let rep = hand.step(&q, &qd, DT, &mut tau).unwrap();
    assert!(rep.saturated_joints > 0);
    assert!(tau.iter().all(|t| t.abs() <= 0.2));
    assert!(tau.iter().any(|t| t.abs() == 0.2));
}

#[test]
fn inactive_finger_gets_damping_only_and_is_left_out_of_coupling() {
    let mut hand = adaptive_hand(Ik::Pinv);
    hand.set_roles([
        FingerRole::Coupled,
        FingerRole::Coupled,
        FingerRole::Coupled,
        FingerRole::Inactive,
    ]);
    let q = q_rest();
    let qd = [0.4; HAND_JOINTS];
    let mut tau = [0.0; HAND_JOINTS];
    hand.start(&q, &qd).unwrap();
    hand.step(&q, &qd, DT, &mut tau).unwrap();
    for t in &tau[12..16] {
        assert!((t + 0.05 * 0.4).abs() < 1e-15);
    }
    let t = hand.telemetry();
    let expect = (0.0 + t.alpha[0] + t.alpha[1] + t.alpha[2]) / 4.0;
    assert!((t.z_coupling - expect).abs() < 1e-15);
}

#[test]
fn rejects_bad_configuration() {
    let chains = SpatialChain::hand();
    let fingers =
        std::array::from_fn(|_| PassiveDsFinger::new(PassiveDsParams::default()).unwrap());
    let mut config = HandConfig::default();
    config.torque_limit[3] = -1.0;
    assert!(HandController::new(chains, fingers, CoupledDs::default(), NoGravity, config).is_err());
}
