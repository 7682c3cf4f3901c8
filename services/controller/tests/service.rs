//! The real handsync-controller binary against a stand-in plant on an isolated loopback bus:
//! what a user of the service sees on joints/command and in health.

mod support;

use std::time::Duration;

use handsync_bus::testing::within;
use handsync_bus::{Qos, TypedPublisher};
use handsync_proto::v1 as pb;
use prost::Message;
use support::plant::{Plant, WAIT, fingertips, pose, torque_limits};

fn within_limits(c: &pb::TorqueCommand) -> bool {
    let l = torque_limits();
    c.torque.len() == 16
        && c.torque
            .iter()
            .zip(l)
            .all(|(t, l)| t.is_finite() && t.abs() <= l)
}

/// No joint state ever: the controller publishes IDLE, zero torque, answering nothing.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idle_zero_torque_before_any_state() {
    let mut p = Plant::start(&[]).await;
    let c = p.command_where(WAIT, |_| true).await;
    assert_eq!(c.mode, pb::ControlMode::Idle as i32);
    assert_eq!(c.state_sequence, 0);
    assert_eq!(c.torque, vec![0.0; 16]);
    assert_eq!(p.stop().await, Some(0));
}

/// Each command answers the state it was computed from; with the object known the built-in
/// approach turns the loop ACTIVE; torques stay within the model's limits while the stand-in
/// plant (a crude joint-space integrator) moves.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn commands_answer_the_right_state_within_limits() {
    answers_within_limits("state").await;
}

/// The same with the cycle run in the bus thread that delivers the state.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn callback_trigger_answers_the_right_state_within_limits() {
    answers_within_limits("callback").await;
}

async fn answers_within_limits(trigger: &str) {
    // Generous watchdog: this test is about answers and limits, not staleness, and a loaded
    // machine can delay a state past 5 ms between its arrival and the cycle.
    let mut p = Plant::start(&["--stale-periods", "200", "--trigger", trigger]).await;
    let mut q = pose();
    p.until_mode(&q, pb::ControlMode::Active).await;
    let mut qd = [0.0; 16];
    let dt = 1e-3;
    let mut nonzero = 0;
    for _ in 0..300 {
        let seq = p.publish_state(&q, &qd).await;
        let c = p
            .command_where(Duration::from_secs(2), |c| c.state_sequence >= seq)
            .await;
        assert_eq!(
            c.state_sequence, seq,
            "the command answers the state just sent"
        );
        assert_eq!(c.mode, pb::ControlMode::Active as i32);
        assert!(within_limits(&c), "torque beyond limits: {:?}", c.torque);
        if c.torque.iter().any(|t| *t != 0.0) {
            nonzero += 1;
        }
        for k in 0..16 {
            qd[k] += (20.0 * c.torque[k] - 2.0 * qd[k]) * dt;
            q[k] += qd[k] * dt;
        }
    }
    assert!(nonzero > 0, "the controller commanded some torque");
    assert_eq!(p.stop().await, Some(0));
}

/// Joint state stops → SAFE_STOP (zero torque) within a few periods; state resumes → ACTIVE.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn stale_state_safe_stop_then_active_again() {
    safe_stop_then_active("state").await;
}

/// The same with the callback trigger, whose watchdog thread runs the stale cycle.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn callback_trigger_stale_state_safe_stop_then_active_again() {
    safe_stop_then_active("callback").await;
}

async fn safe_stop_then_active(trigger: &str) {
    let mut p = Plant::start(&["--stale-periods", "5", "--trigger", trigger]).await;
    let q = pose();
    p.until_mode(&q, pb::ControlMode::Active).await;
    let qd = [0.1; 16];
    let last = p.publish_state(&q, &qd).await;
    // Silence: the watchdog (park_timeout = one period) must switch to SAFE_STOP, answering
    // the last state seen. On a loaded machine the watchdog may already have fired once in the
    // gap before `last` was published (a safe stop answering an older state), so wait for the
    // one that answers `last`.
    let c = p
        .command_where(WAIT, |c| {
            c.mode == pb::ControlMode::SafeStop as i32 && c.state_sequence == last
        })
        .await;
    // The last q̇ (0.1) is stale: nothing justifies damping it, the safe stop is zero torque.
    assert_eq!(c.torque, vec![0.0; 16], "safe stop on a stale state");
    // Fresh state again → ACTIVE.
    let c = p.until_mode(&q, pb::ControlMode::Active).await;
    assert!(c.state_sequence > last);
    assert!(within_limits(&c));
    assert_eq!(p.stop().await, Some(0));
}

/// NaN and short joint states are rejected at the boundary: never answered, counted as
/// invalid in the controller's health; the loop carries on with good states.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_joint_states_are_rejected_and_counted() {
    // Generous watchdog: while the test sets up its health subscriber no state is sent, and a
    // safe stop would answer every period, crowding the command channel.
    let mut p = Plant::start(&["--stale-periods", "200"]).await;
    let q = pose();
    p.until_mode(&q, pb::ControlMode::Active).await;
    let (_health_sub, mut health) = p
        .node
        .subscribe_channel::<pb::Health>(&p.keys.health_all(), 64)
        .await
        .expect("health subscriber");
    let mut nan = Plant::joint_state(&q, &[0.0; 16]);
    nan.velocity[3] = f64::NAN;
    let mut short = Plant::joint_state(&q, &[0.0; 16]);
    short.position.pop();
    let mut bad_seqs = Vec::new();
    for mut m in [nan, short] {
        bad_seqs.push(p.state.stamp(&mut m));
        p.state.put_raw(m.encode_to_vec()).await.expect("put");
    }
    // A good state after them is answered (republished until answered: on a loaded machine a
    // single control-class sample can be dropped by the transport).
    let c = within(WAIT, async {
        loop {
            let good = p.publish_state(&q, &[0.0; 16]).await;
            let until = tokio::time::Instant::now() + Duration::from_millis(300);
            while let Ok(Some((_, c))) = tokio::time::timeout_at(until, p.commands.recv()).await {
                if c.state_sequence == good {
                    return c;
                }
            }
        }
    })
    .await
    .expect("a good state after the bad ones is answered");
    assert!(within_limits(&c));
    let state_key = p.keys.joints_state();
    let invalid = within(WAIT, async {
        loop {
            let (_, h) = health.recv().await.expect("health");
            if h.service != "controller" {
                continue;
            }
            if let Some(k) = h.counters.iter().find(|k| k.key == state_key)
                && k.invalid >= 2
            {
                return k.invalid;
            }
        }
    })
    .await
    .expect("health reports the invalid states");
    assert_eq!(invalid, 2);
    // Nothing ever answered the bad ones.
    while let Ok((_, c)) = p.commands.try_recv() {
        assert!(
            !bad_seqs.contains(&c.state_sequence),
            "answered a rejected state"
        );
    }
    assert_eq!(p.stop().await, Some(0));
}

/// Telemetry arrives with the controller's name, four fingers and the loop counters.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn telemetry_is_published() {
    let mut p = Plant::start(&["--controller", "passive-ds"]).await;
    let (_sub, mut tel) = p
        .node
        .subscribe_channel::<pb::ControllerTelemetry>(&p.keys.controller_telemetry(), 256)
        .await
        .expect("telemetry subscriber");
    let q = pose();
    p.until_mode(&q, pb::ControlMode::Active).await;
    // Keep the state fresh (1 ms) while waiting for an ACTIVE telemetry sample.
    let t = within(WAIT, async {
        loop {
            p.publish_state(&q, &[0.0; 16]).await;
            tokio::time::sleep(Duration::from_millis(1)).await;
            while let Ok((_, t)) = tel.try_recv() {
                if t.mode == pb::ControlMode::Active as i32 {
                    return t;
                }
            }
        }
    })
    .await
    .expect("active telemetry");
    assert_eq!(t.controller, "passive-ds");
    assert_eq!(t.fingers.len(), 4);
    assert!(t.cycles > 0);
    assert!(t.fingers.iter().all(|f| f.torque.len() == 4 && f.coupled));
    assert_eq!(p.stop().await, Some(0));
}

/// The stand-in plant (relaxed watchdog, no object known) and a task-goal publisher.
async fn plant_taking_goals() -> (Plant, TypedPublisher<pb::TaskGoal>) {
    let p = Plant::start(&["--stale-periods", "200"]).await;
    let goals = p
        .node
        .publisher::<pb::TaskGoal>(&p.keys.task_goal(), Qos::Reliable)
        .await
        .expect("goal publisher");
    (p, goals)
}

/// Every finger from its fingertip to 1 cm further along x; `far_middle`: the middle finger's
/// attractor 1 m from the hand instead.
fn attractors(tips: &[[f64; 3]; 4], far_middle: bool) -> Vec<pb::FingerAttractors> {
    (0..4)
        .map(|i| pb::FingerAttractors {
            finger: i as i32 + 1,
            role: pb::FingerRole::Contributing as i32,
            x1: vec![tips[i].into()],
            x2: vec![
                if far_middle && i == 1 {
                    [1.0, 0.0, 0.0]
                } else {
                    [tips[i][0] + 0.01, tips[i][1], tips[i][2]]
                }
                .into(),
            ],
        })
        .collect()
}

/// Publishes states until the controller answers one and the goal publisher has a
/// subscriber: before that the first states may go unanswered, the first goal unheard.
async fn goals_heard(p: &mut Plant, goals: &TypedPublisher<pb::TaskGoal>, q: &[f64; 16]) {
    within(WAIT, async {
        loop {
            let seq = p.publish_state(q, &[0.0; 16]).await;
            let answer = tokio::time::timeout(Duration::from_millis(20), p.commands.recv()).await;
            if matches!(answer, Ok(Some((_, c))) if c.state_sequence == seq)
                && goals.has_subscribers().await
            {
                return;
            }
        }
    })
    .await
    .expect("discovery");
}

/// A task goal with an attractor 1 m from the hand (another frame or unit) is refused: the
/// controller, which has no other plan (no object known), stays IDLE on it; the same goal
/// with every attractor reachable turns it ACTIVE.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unreachable_task_goal_is_refused() {
    let (mut p, goals) = plant_taking_goals().await;
    let q = pose();
    let tips = fingertips(&q);
    let goal = |far: bool| pb::TaskGoal {
        z_desired: 0.0,
        name: if far { "far" } else { "near" }.into(),
        fingers: attractors(&tips, far),
        ..Default::default()
    };
    let qd = [0.0; 16];
    goals_heard(&mut p, &goals, &q).await;
    goals.put(goal(true)).await.expect("far goal");
    for _ in 0..300 {
        let seq = p.publish_state(&q, &qd).await;
        let c = p.command_where(WAIT, |c| c.state_sequence >= seq).await;
        assert_eq!(
            c.mode,
            pb::ControlMode::Idle as i32,
            "the far goal was applied"
        );
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    goals.put(goal(false)).await.expect("near goal");
    let c = within(WAIT, async {
        loop {
            let seq = p.publish_state(&q, &qd).await;
            let c = p.command_where(WAIT, |c| c.state_sequence >= seq).await;
            if c.mode == pb::ControlMode::Active as i32 {
                return c;
            }
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
    })
    .await
    .expect("the reachable goal turns the loop ACTIVE");
    assert!(within_limits(&c));
    assert_eq!(p.stop().await, Some(0));
}

/// A task goal with a start stamp waits for the first joint state stamped at or after it:
/// every state stamped before it is answered IDLE (no other plan: no object known), and the
/// states after it turn the loop ACTIVE.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn scheduled_task_goal_starts_at_its_stamp() {
    let (mut p, goals) = plant_taking_goals().await;
    let q = pose();
    let qd = [0.0; 16];
    let tips = fingertips(&q);
    goals_heard(&mut p, &goals, &q).await;
    // The plant stamps its states with the wall clock.
    let start = handsync_bus::wall_clock_ns() + 1_000_000_000;
    let goal = pb::TaskGoal {
        name: "later".into(),
        start_stamp_ns: start,
        fingers: attractors(&tips, false),
        ..Default::default()
    };
    goals.put(goal).await.expect("scheduled goal");
    let mut before = 0;
    let active = within(WAIT, async {
        loop {
            let seq = p.publish_state(&q, &qd).await;
            // Stamped no later than now.
            let stamped_before_start = handsync_bus::wall_clock_ns() < start;
            let c = p.command_where(WAIT, |c| c.state_sequence >= seq).await;
            if stamped_before_start {
                before += 1;
                assert_eq!(
                    c.mode,
                    pb::ControlMode::Idle as i32,
                    "the goal started before its stamp"
                );
            } else if c.mode == pb::ControlMode::Active as i32 {
                return c;
            }
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
    })
    .await
    .expect("the goal turns the loop ACTIVE after its stamp");
    assert!(before > 10, "only {before} states before the start");
    assert!(within_limits(&active));
    assert_eq!(p.stop().await, Some(0));
}
