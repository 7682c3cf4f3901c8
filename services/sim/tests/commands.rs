//! Bad commands are rejected and counted by the plant; torques are clamped to the motors'
//! limits whatever arrives; the lifecycle is enforced.

use handsync_sim::{
    CommandError, GravityPose, Lifecycle, Plant, PlantOptions, SceneConfig, SimError,
};

fn hand() -> Plant {
    let mut config = SceneConfig::named("hand").expect("hand");
    config.gravity = GravityPose::X;
    Plant::new(config, PlantOptions::default()).expect("compiles")
}

#[test]
fn stepping_needs_a_started_plant() {
    let mut p = hand();
    assert_eq!(p.lifecycle(), Lifecycle::Created);
    assert!(matches!(p.step(), Err(SimError::Lifecycle { .. })));
    p.start().expect("start");
    p.step().expect("running");
    p.stop();
    assert!(matches!(p.step(), Err(SimError::Lifecycle { .. })));
    p.start().expect("restart");
    assert!(p.time() < 1e-12, "restart resets time");
}

#[test]
fn bad_commands_are_rejected_counted_and_do_not_reach_the_motors() {
    let mut p = hand();
    p.start().expect("start");
    p.command(Some(1), &[0.2; 16]).expect("good command");
    assert_eq!(
        p.command(Some(2), &[0.1; 12]),
        Err(CommandError::WrongLength(12))
    );
    assert_eq!(
        p.command(Some(3), &[0.1; 17]),
        Err(CommandError::WrongLength(17))
    );
    let mut nan = [0.1; 16];
    nan[9] = f64::NAN;
    assert!(matches!(
        p.command(Some(4), &nan),
        Err(CommandError::NonFinite { index: 9, .. })
    ));
    let mut inf = [0.1; 16];
    inf[0] = f64::INFINITY;
    assert!(p.command(Some(5), &inf).is_err());
    assert_eq!(
        p.command(Some(1), &[0.3; 16]),
        Err(CommandError::Stale { seq: 1, last: 1 })
    );
    let stats = p.command_stats();
    assert_eq!(stats.accepted, 1);
    assert_eq!(
        (
            stats.rejected_wrong_length,
            stats.rejected_non_finite,
            stats.rejected_stale
        ),
        (2, 2, 1)
    );
    p.step().expect("step");
    let tau = p.joint_state().tau;
    assert!(
        tau.iter().all(|&t| (t - 0.2).abs() < 1e-12),
        "the last good command is held: {tau:?}"
    );
}

#[test]
fn torques_are_clamped_to_the_model_limits() {
    let mut p = hand();
    p.start().expect("start");
    let mut tau = [0.0; 16];
    for (i, t) in tau.iter_mut().enumerate() {
        *t = if i % 2 == 0 { 50.0 } else { -1e12 };
    }
    tau[5] = 0.25;
    p.command(None, &tau).expect("finite, accepted");
    p.step().expect("step");
    let applied = p.joint_state().tau;
    for (i, a) in applied.iter().enumerate() {
        let expected = if i == 5 {
            0.25
        } else if i % 2 == 0 {
            0.7
        } else {
            -0.7
        };
        assert!((a - expected).abs() < 1e-12, "joint {i}: {a}");
    }
    assert_eq!(p.command_stats().clamped_values, 15);
    assert_eq!(p.command_stats().clamped_commands, 1);
}

#[test]
fn a_scripted_torque_moves_the_joint_the_way_it_pushes() {
    let mut p = hand();
    p.start().expect("start");
    let q0 = p.joint_state().q;
    let mut tau = [0.0; 16];
    tau[5] = 0.3; // middle finger j1 flexes
    tau[13] = -0.3; // thumb j1 the other way
    p.command(None, &tau).expect("command");
    p.advance(0.05).expect("steps");
    let q = p.joint_state().q;
    assert!(q[5] > q0[5] + 0.05, "mfj1 {} → {}", q0[5], q[5]);
    assert!(q[13] < q0[13] - 0.05, "thj1 {} → {}", q0[13], q[13]);
}

mod invariants {
    use handsync_sim::TorqueGate;
    use proptest::prelude::*;

    fn any_value() -> impl Strategy<Value = f64> {
        prop_oneof![
            -5.0f64..5.0,
            any::<f64>(),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY)
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Whatever arrives, the held torques stay finite and within the limits, and every
        /// command is either accepted or counted as rejected.
        #[test]
        fn held_torques_always_within_limits(cmds in prop::collection::vec(prop::collection::vec(any_value(), 14..18), 1..20)) {
            let mut gate = TorqueGate::new([(-0.7, 0.7); 16]);
            let mut held = [0.0; 16];
            for c in &cmds {
                let _ = gate.admit(None, c, &mut held);
                prop_assert!(held.iter().all(|t| t.is_finite() && (-0.7..=0.7).contains(t)));
            }
            let s = gate.stats();
            prop_assert_eq!(s.accepted + s.rejected(), cmds.len() as u64);
        }
    }
}

#[test]
fn a_held_hand_stays_at_its_start_while_a_free_one_falls() {
    let q_start = |p: &Plant| p.joint_state().q;
    let mut held = hand();
    held.start().expect("start");
    let q0 = q_start(&held);
    let mut free = hand();
    free.start().expect("start");
    for _ in 0..500 {
        held.hold_hand_at_start().expect("running");
        held.step().expect("step");
        free.step().expect("step");
    }
    let drift = |p: &Plant| {
        q_start(p)
            .iter()
            .zip(&q0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    assert!(drift(&held) < 1e-3, "held hand moved {} rad", drift(&held));
    assert!(
        drift(&free) > 0.05,
        "free hand fell only {} rad",
        drift(&free)
    );
    let mut stopped = hand();
    assert!(matches!(
        stopped.hold_hand_at_start(),
        Err(SimError::Lifecycle { .. })
    ));
}
