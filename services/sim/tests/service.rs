//! The real `handsync-sim` binary on an isolated loopback zenoh session: lockstep follows
//! MuJoCo exactly, bad commands are rejected and counted while the sim keeps running, and the
//! sensor streams come at their rates in simulated time.

use handsync_bus::testing::{
    DEFAULT_WAIT, ServiceProcess, free_port, listening_peer, wait_until, within,
};
use handsync_bus::{Keys, Node, NodeOptions, Qos, TypedPublisher};
use handsync_proto::{
    Clock, ContactFrame, ContactStatus, Header, Health, JointState, ObjectState, TactileFrame,
    TorqueCommand,
};
use handsync_sim::{GravityPose, Plant, PlantOptions, SceneConfig};
use prost::Message;
use std::process::Stdio;
use std::time::Duration;

/// A constant torque: flexes every finger; joint 0 and the thumb's base beyond the motor
/// limits, so the plant has to clamp them.
const TAU: [f64; 16] = [
    5.0, 0.25, 0.2, 0.15, 0.0, 0.25, 0.2, 0.15, 0.0, 0.25, 0.2, 0.15, -5.0, 0.2, 0.2, 0.15,
];

fn spawn_sim(endpoint: &str, args: &[&str]) -> ServiceProcess {
    let listen = format!("tcp/127.0.0.1:{}", free_port().expect("a free port"));
    ServiceProcess::spawn(
        ServiceProcess::command(env!("CARGO_BIN_EXE_handsync-sim"))
            .args(["--hand", "left", "--connect", endpoint, "--listen", &listen])
            // The test node's publishers stamp their headers `simtest/ctl`.
            .args(["--controller-source", "simtest/ctl"])
            .args(args)
            .env_remove("HANDSYNC_SIM_COMMAND_TIMEOUT_MS")
            .env_remove("HANDSYNC_SIM_CONTROLLER_SOURCE")
            .env("RUST_LOG", "error")
            .stdout(Stdio::null()),
    )
    .expect("handsync-sim starts")
}

async fn test_node() -> (Node, String, Keys) {
    let (session, endpoint) = listening_peer().await.expect("loopback peer");
    let node = Node::with_session(session, "left", "simtest", "ctl", NodeOptions::default())
        .await
        .expect("node");
    let keys = node.keys().clone();
    (node, endpoint, keys)
}

fn sim_seconds(h: &Option<Header>) -> f64 {
    h.as_ref().map_or(f64::NAN, |h| h.stamp_ns as f64 * 1e-9)
}

async fn exit_code(sim: &mut ServiceProcess, limit: Duration) -> Option<i32> {
    within(limit, sim.child().wait())
        .await
        .expect("the sim exits in time")
        .expect("wait")
        .code()
}

/// (a) Lockstep, a scripted constant torque answering every state: the published joint states
/// equal an in-process MuJoCo run fed the same torques step for step.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lockstep_joint_states_follow_mujoco_step_for_step() {
    let (node, endpoint, keys) = test_node().await;
    let (_sub, mut states) = node
        .subscribe_channel::<JointState>(&keys.joints_state(), 4096)
        .await
        .expect("subscribe");
    let command = node
        .publisher::<TorqueCommand>(&keys.joints_command(), Qos::Control)
        .await
        .expect("publisher");
    let duration = 0.3;
    let mut sim = spawn_sim(
        &endpoint,
        &[
            "--scene",
            "hand",
            "--stepping",
            "lockstep",
            "--lockstep-timeout-ms",
            "500",
            "--duration",
            "0.3",
        ],
    );
    let mut got: Vec<JointState> = Vec::new();
    within(Duration::from_secs(20), async {
        while let Some((_, js)) = states.recv().await {
            let seq = js.header.as_ref().map_or(0, |h| h.sequence);
            command
                .put(TorqueCommand {
                    torque: TAU.to_vec(),
                    state_sequence: seq,
                    ..Default::default()
                })
                .await
                .expect("put");
            let t = sim_seconds(&js.header);
            got.push(js);
            if t >= duration - 1e-9 {
                break;
            }
        }
    })
    .await
    .unwrap_or_else(|e| {
        panic!(
            "the sim publishes every state up to --duration within 20 s: {e}; got {} states, last at {:?} s",
            got.len(),
            got.last().map(|js| sim_seconds(&js.header))
        )
    });
    assert_eq!(exit_code(&mut sim, DEFAULT_WAIT).await, Some(0));

    let dt = 0.001;
    let step_of = |js: &JointState| (sim_seconds(&js.header) / dt).round() as usize;
    for w in got.windows(2) {
        assert_eq!(step_of(&w[1]), step_of(&w[0]) + 1, "one period per state");
        assert_eq!(
            w[1].header.as_ref().map(|h| h.sequence),
            w[0].header.as_ref().map(|h| h.sequence + 1),
            "no state lost"
        );
    }
    assert!(got.iter().all(|js| {
        js.header
            .as_ref()
            .is_some_and(|h| h.clock == Clock::Sim as i32 && h.source == "sim/left")
    }));
    let first = step_of(&got[0]);
    assert!(first <= 5, "discovery took {first} timeouts");
    assert!(got.len() >= 295, "{} states", got.len());

    // The same run in process: zero torque until the first answered state, then whatever the
    // sim reports it applied (measured_torque of the next state = the step's torque).
    let mut config = SceneConfig::named("hand").expect("scene");
    config.gravity = GravityPose::Z;
    let mut plant = Plant::new(config, PlantOptions::default()).expect("plant");
    plant.start().expect("start");
    plant.command(None, &TAU).expect("command");
    let clamped = *plant.held_torque();
    assert!(
        clamped[0] < 5.0 && clamped[12] > -5.0,
        "TAU exceeds the limits"
    );
    plant.command(None, &[0.0; 16]).expect("zero");
    let mut by_step = vec![None; step_of(got.last().expect("states")) + 1];
    for js in &got {
        by_step[step_of(js)] = Some(js);
    }
    let mut worst: f64 = 0.0;
    for (k, js) in by_step.iter().enumerate() {
        if let Some(js) = js {
            let s = plant.joint_state();
            assert!((s.time - k as f64 * dt).abs() < 1e-9);
            for j in 0..16 {
                worst = worst
                    .max((s.q[j] - js.position[j]).abs())
                    .max((s.qd[j] - js.velocity[j]).abs());
            }
            assert!((plant.wrist_angle() - js.wrist_angle).abs() < 1e-9);
        }
        if let Some(Some(next)) = by_step.get(k + 1) {
            plant.command(None, &next.measured_torque).expect("replay");
            if k > first {
                assert_eq!(
                    next.measured_torque,
                    clamped.to_vec(),
                    "state {k}: the answer to the previous state was applied, clamped"
                );
            }
        }
        if k + 1 < by_step.len() {
            plant.step().expect("step");
        }
    }
    assert!(
        worst < 1e-9,
        "published state differs from MuJoCo by {worst}"
    );
    let (q0, q1) = (&got[0].position, &got[got.len() - 1].position);
    assert!(
        q1[1] - q0[1] > 0.05,
        "the index finger flexes under +0.25 N·m: {} → {}",
        q0[1],
        q1[1]
    );
}

fn rejected_in(h: &Health) -> Option<u64> {
    h.detail
        .strip_prefix("rejected commands: ")?
        .split(' ')
        .next()?
        .parse()
        .ok()
}

async fn put_raw(p: &TypedPublisher<TorqueCommand>, torque: Vec<f64>, seq: u64) {
    put_from(p, "simtest/ctl", torque, seq).await;
}

async fn put_from(p: &TypedPublisher<TorqueCommand>, source: &str, torque: Vec<f64>, seq: u64) {
    put_stamped(p, source, torque, seq, 0).await;
}

async fn put_stamped(
    p: &TypedPublisher<TorqueCommand>,
    source: &str,
    torque: Vec<f64>,
    seq: u64,
    stamp_ns: u64,
) {
    let m = TorqueCommand {
        header: Some(Header {
            sequence: seq,
            stamp_ns,
            source: source.into(),
            ..Default::default()
        }),
        torque,
        ..Default::default()
    };
    p.put_raw(m.encode_to_vec()).await.expect("put");
}

/// (b) Wrong length, NaN, undecodable, stale and foreign-source commands are rejected and
/// counted in health; the sim keeps running, applies the next good command and stops cleanly
/// on SIGTERM.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_commands_are_rejected_and_counted_and_the_sim_keeps_running() {
    let (node, endpoint, keys) = test_node().await;
    let (_s1, mut states) = node
        .subscribe_channel::<JointState>(&keys.joints_state(), 8192)
        .await
        .expect("subscribe");
    let (_s2, mut health) = node
        .subscribe_channel::<Health>(&keys.health("sim", "left").expect("key"), 64)
        .await
        .expect("subscribe");
    let command = node
        .publisher::<TorqueCommand>(&keys.joints_command(), Qos::Reliable)
        .await
        .expect("publisher");
    let mut sim = spawn_sim(&endpoint, &["--scene", "hand", "--stepping", "realtime"]);
    within(DEFAULT_WAIT, states.recv())
        .await
        .expect("a first state");
    wait_until(DEFAULT_WAIT, async || command.has_subscribers().await)
        .await
        .expect("the sim subscribes to commands");

    put_raw(&command, vec![0.1; 15], 10).await;
    let mut nan = vec![0.0; 16];
    nan[4] = f64::NAN;
    put_raw(&command, nan, 11).await;
    command
        .put_raw(vec![0xff, 0xff, 0xff, 0x01])
        .await
        .expect("put");
    // Accepted, and seen applied before the stale one goes out (the slot keeps only the
    // latest command, so sending both at once could hide the first).
    let mut marked = [0.0; 16];
    marked[2] = 0.01;
    put_raw(&command, marked.to_vec(), 12).await;
    within(Duration::from_secs(10), async {
        while states.recv().await.expect("state").1.measured_torque[2] != 0.01 {}
    })
    .await
    .expect("command 12 applied");
    marked[2] = 0.02;
    put_raw(&command, marked.to_vec(), 9).await; // stale: 9 after 12
    // Another source, however fresh its sequence: not the configured controller.
    put_from(&command, "intruder/x", marked.to_vec(), 1000).await;

    let h = within(Duration::from_secs(10), async {
        loop {
            let (_, h) = health.recv().await.expect("health");
            if rejected_in(&h) == Some(5) {
                break h;
            }
        }
    })
    .await
    .expect("health reports 5 rejected commands");
    assert_eq!(h.state, "running");
    assert!(
        h.detail
            .contains("(invalid 2, undecodable 1, stale 1, foreign 1); sim time"),
        "{}",
        h.detail
    );

    // Still running: a good command is applied (clamped) and shows up as applied torque.
    let mut good = [0.0; 16];
    good[1] = 0.3;
    good[0] = 9.0;
    put_raw(&command, good.to_vec(), 13).await;
    let applied = within(Duration::from_secs(10), async {
        loop {
            let (_, js) = states.recv().await.expect("state");
            if js.measured_torque[1] == 0.3 {
                break js;
            }
        }
    })
    .await
    .expect("the good command is applied");
    assert!(applied.measured_torque[0] > 0.0 && applied.measured_torque[0] < 9.0);

    let status = sim
        .terminate(Duration::from_secs(5))
        .await
        .expect("exits within 5 s of SIGTERM");
    assert_eq!(status.code(), Some(0), "exits 0 on SIGTERM");
}

/// (c) Object pose at 250 Hz, tactile frames at 60 Hz per finger and contacts at 60 Hz, counted
/// over half a second of simulated time (lockstep with no controller: it advances on timeouts).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sensor_streams_come_at_their_rates_in_simulated_time() {
    let (node, endpoint, keys) = test_node().await;
    let (_a, mut objects) = node
        .subscribe_channel::<ObjectState>(&keys.object_state(), 8192)
        .await
        .expect("subscribe");
    let (_b, mut tactile) = node
        .subscribe_channel::<TactileFrame>(&keys.tactile_raw_all(), 8192)
        .await
        .expect("subscribe");
    let (_c, mut contacts) = node
        .subscribe_channel::<ContactFrame>(&keys.debug_contact_all(), 8192)
        .await
        .expect("subscribe");
    let mut sim = spawn_sim(
        &endpoint,
        &[
            "--scene",
            "cuboid",
            "--stepping",
            "lockstep",
            "--lockstep-timeout-ms",
            "1",
            "--duration",
            "2.0",
        ],
    );
    assert_eq!(exit_code(&mut sim, Duration::from_secs(20)).await, Some(0));
    tokio::time::sleep(Duration::from_millis(200)).await;
    let window = |h: &Option<Header>| (1.0 - 1e-9..1.5 - 1e-9).contains(&sim_seconds(h));

    let mut n_object = 0;
    while let Ok((_, o)) = objects.try_recv() {
        let h = o.header.as_ref().expect("header");
        assert_eq!(h.clock, Clock::Sim as i32);
        assert_eq!((o.frame.as_str(), o.name.as_str()), ("palm", "cuboid"));
        n_object += usize::from(window(&o.header));
    }
    assert_eq!(n_object, 125, "250 Hz over 0.5 s");

    let mut n_tactile = [0usize; 5];
    while let Ok((key, f)) = tactile.try_recv() {
        assert!(f.synthetic && f.electrodes.len() == 19, "{key}");
        assert!(key.ends_with("/raw"));
        n_tactile[f.finger as usize] += usize::from(window(&f.header));
    }
    for (finger, n) in n_tactile.iter().enumerate().skip(1) {
        assert!((29..=31).contains(n), "finger {finger}: {n} tactile frames");
    }

    let mut n_contact = [0usize; 5];
    let mut touching = 0;
    while let Ok((_, c)) = contacts.try_recv() {
        assert_eq!(c.frame, "palm");
        if c.status == ContactStatus::InContact as i32 {
            touching += 1;
            let n = c.normal.expect("normal");
            let t = c.tangent.expect("tangent");
            let norm = (n.x * n.x + n.y * n.y + n.z * n.z).sqrt();
            assert!((norm - 1.0).abs() < 1e-9 && (n.x * t.x + n.y * t.y + n.z * t.z).abs() < 1e-9);
            assert!(c.force > 0.0);
        }
        n_contact[c.finger as usize] += usize::from(window(&c.header));
    }
    for (finger, n) in n_contact.iter().enumerate().skip(1) {
        assert!((29..=31).contains(n), "finger {finger}: {n} contact frames");
    }
    // No controller: the fingers rest in the pre-grasp; whether they touch the held cuboid is
    // the scene's business, so only the frames' consistency is checked above.
    let _ = touching;
}

/// (d) The hand-over: the scene holds the object until `--release-after` simulated seconds
/// after the first ACTIVE command. A controller that only answers IDLE (zero torque, not
/// driving the hand) never starts the count and the object stays put; ACTIVE answers release
/// it and it falls out of the open hand (`--grip-wait 0`), or, with a grip wait, it stays held
/// while the fingers have not closed on it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_object_is_released_only_after_active_commands() {
    let moved = |mode: handsync_proto::ControlMode, grip_wait: &'static str| async move {
        let (node, endpoint, keys) = test_node().await;
        let (_s, mut states) = node
            .subscribe_channel::<JointState>(&keys.joints_state(), 4096)
            .await
            .expect("subscribe states");
        let (_o, mut objects) = node
            .subscribe_channel::<ObjectState>(&keys.object_state(), 4096)
            .await
            .expect("subscribe objects");
        let command = node
            .publisher::<TorqueCommand>(&keys.joints_command(), Qos::Control)
            .await
            .expect("publisher");
        let mut sim = spawn_sim(
            &endpoint,
            &[
                "--scene",
                "cuboid",
                "--stepping",
                "lockstep",
                "--release-after",
                "0.05",
                "--grip-wait",
                grip_wait,
                "--duration",
                "0.4",
            ],
        );
        let mut first: Option<[f64; 3]> = None;
        let mut last = [f64::NAN; 3];
        within(Duration::from_secs(30), async {
            loop {
                tokio::select! {
                    s = states.recv() => {
                        let Some((_, js)) = s else { break };
                        let seq = js.header.as_ref().map_or(0, |h| h.sequence);
                        command
                            .put(TorqueCommand {
                                torque: vec![0.0; 16],
                                state_sequence: seq,
                                mode: mode as i32,
                                ..Default::default()
                            })
                            .await
                            .expect("put");
                    }
                    o = objects.recv() => {
                        let Some((_, o)) = o else { break };
                        let p = o.position.unwrap_or_default();
                        last = [p.x, p.y, p.z];
                        first.get_or_insert(last);
                    }
                    _ = sim.child().wait() => break,
                }
            }
        })
        .await
        .expect("the sim runs its 0.4 s");
        let first = first.expect("object states arrived");
        ((0..3).map(|k| (last[k] - first[k]).powi(2)).sum::<f64>()).sqrt()
    };
    let idle = moved(handsync_proto::ControlMode::Idle, "0").await;
    let active = moved(handsync_proto::ControlMode::Active, "0").await;
    // Zero torques never close the fingers on it: with a grip wait it is still held.
    let waiting = moved(handsync_proto::ControlMode::Active, "1.0").await;
    assert!(
        waiting < 0.01,
        "ACTIVE answers, no grip, inside --grip-wait: held (moved {waiting} m)"
    );
    // Held by a soft weld: it settles by a few mm (2.7 mm measured), it does not fall.
    assert!(
        idle < 0.01,
        "IDLE answers: the object stays held (moved {idle} m)"
    );
    assert!(
        active > 0.05,
        "ACTIVE answers: released, it falls (moved {active} m)"
    );
}

fn command_timeouts_in(h: &Health) -> Option<(u64, f64)> {
    let rest = h.detail.split("command timeouts ").nth(1)?;
    let (n, rest) = rest.split_once(" (zero torque ")?;
    let ms = rest.split_once(" ms after")?.0;
    Some((n.parse().ok()?, ms.parse().ok()?))
}

/// (e) The plant's fail-safe: commands stop → within --command-timeout-ms (default 5 ms) the
/// sim applies zero torque, holds it, counts the firing in health; the next valid command is
/// applied again.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn no_valid_command_for_the_timeout_zeroes_the_torque() {
    let (node, endpoint, keys) = test_node().await;
    let (_s1, mut states) = node
        .subscribe_channel::<JointState>(&keys.joints_state(), 1 << 16)
        .await
        .expect("subscribe");
    let (_s2, mut health) = node
        .subscribe_channel::<Health>(&keys.health("sim", "left").expect("key"), 64)
        .await
        .expect("subscribe");
    let command = node
        .publisher::<TorqueCommand>(&keys.joints_command(), Qos::Control)
        .await
        .expect("publisher");
    let sim = spawn_sim(&endpoint, &["--scene", "hand", "--stepping", "realtime"]);
    within(DEFAULT_WAIT, states.recv())
        .await
        .expect("a first state");
    wait_until(DEFAULT_WAIT, async || command.has_subscribers().await)
        .await
        .expect("the sim subscribes to commands");
    let mut tau = [0.0; 16];
    tau[1] = 0.05;
    // A controller answering every state for a while, then gone.
    within(Duration::from_secs(10), async {
        let mut answered = 0;
        while answered < 200 {
            let (_, js) = states.recv().await.expect("state");
            command
                .put(TorqueCommand {
                    torque: tau.to_vec(),
                    state_sequence: js.header.as_ref().map_or(0, |h| h.sequence),
                    ..Default::default()
                })
                .await
                .expect("put");
            answered += usize::from(js.measured_torque[1] == 0.05);
        }
    })
    .await
    .expect("200 states with the command applied");
    // Silence. Every state from here on: the held command until the fail-safe fires, then zero.
    let zeroed = within(Duration::from_secs(10), async {
        loop {
            let (_, js) = states.recv().await.expect("state");
            if js.measured_torque.iter().all(|&t| t == 0.0) {
                break js;
            }
            assert_eq!(js.measured_torque[1], 0.05, "the held command, or zero");
        }
    })
    .await
    .expect("zero torque after the command timeout");
    let after = within(Duration::from_secs(10), async {
        let mut n = 0;
        while n < 100 {
            let (_, js) = states.recv().await.expect("state");
            assert!(js.measured_torque.iter().all(|&t| t == 0.0), "zero is held");
            n += 1;
        }
        n
    })
    .await
    .expect("100 more states");
    assert_eq!(after, 100);
    // The detail is refreshed every 250 ms: a health published 300 ms after the zero torque
    // reports this firing as the last (earlier ones: a test answer that came late).
    let since = std::time::Instant::now();
    let (fired, silence_ms) = within(Duration::from_secs(10), async {
        loop {
            let (_, h) = health.recv().await.expect("health");
            if since.elapsed() < Duration::from_millis(300) {
                continue;
            }
            if let Some((n, ms)) = command_timeouts_in(&h)
                && n >= 1
            {
                break (n, ms);
            }
        }
    })
    .await
    .expect("health counts the command timeout");
    eprintln!(
        "fail-safe: zero torque at sim t = {:.3} s, {silence_ms:.3} ms after the last valid command ({fired} firing(s))",
        sim_seconds(&zeroed.header)
    );
    assert!(fired >= 1);
    assert!(
        (5.0..=10.0).contains(&silence_ms),
        "zero torque {silence_ms} ms after the last command (timeout 5 ms, bound 10 ms)"
    );
    // A valid command again: applied.
    tau[1] = 0.07;
    let mut seen = false;
    within(Duration::from_secs(10), async {
        while !seen {
            let (_, js) = states.recv().await.expect("state");
            seen = js.measured_torque[1] == 0.07;
            command
                .put(TorqueCommand {
                    torque: tau.to_vec(),
                    state_sequence: js.header.as_ref().map_or(0, |h| h.sequence),
                    ..Default::default()
                })
                .await
                .expect("put");
        }
    })
    .await
    .expect("commands are applied again");
    drop(sim);
}

/// (f) Freshness across a controller restart: a new session (sequence from 1 again, stamped
/// later) is applied; the old session replayed afterwards — even with sequence numbers above
/// the new session's — is rejected as stale and counted.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restarted_controller_is_followed_and_a_replayed_session_is_not() {
    let (node, endpoint, keys) = test_node().await;
    let (_s1, mut states) = node
        .subscribe_channel::<JointState>(&keys.joints_state(), 1 << 16)
        .await
        .expect("subscribe");
    let (_s2, mut health) = node
        .subscribe_channel::<Health>(&keys.health("sim", "left").expect("key"), 64)
        .await
        .expect("subscribe");
    let command = node
        .publisher::<TorqueCommand>(&keys.joints_command(), Qos::Reliable)
        .await
        .expect("publisher");
    // A long fail-safe timeout: this test is about which commands are applied.
    let sim = spawn_sim(
        &endpoint,
        &[
            "--scene",
            "hand",
            "--stepping",
            "realtime",
            "--command-timeout-ms",
            "1000",
        ],
    );
    within(DEFAULT_WAIT, states.recv())
        .await
        .expect("a first state");
    wait_until(DEFAULT_WAIT, async || command.has_subscribers().await)
        .await
        .expect("the sim subscribes to commands");
    let applied = async |states: &mut tokio::sync::mpsc::Receiver<(String, JointState)>, v: f64| {
        within(Duration::from_secs(10), async {
            while states.recv().await.expect("state").1.measured_torque[2] != v {}
        })
        .await
        .is_ok()
    };
    let marked = |v: f64| {
        let mut t = vec![0.0; 16];
        t[2] = v;
        t
    };
    let ctl = "simtest/ctl";
    // Session A: sequence 1..=100 stamped 1e9 + seq ns. Its last command has a torque of its
    // own, and the test waits for it: had the sim seen only an early one of A (it reads the
    // latest command once per period, and a loaded machine can starve it), B's sequence would
    // continue A's session rather than start one.
    let last_of = |seq: u64, last: u64, v: f64| if seq == last { v + 0.005 } else { v };
    for seq in 1..=100 {
        let v = last_of(seq, 100, 0.01);
        put_stamped(&command, ctl, marked(v), seq, 1_000_000_000 + seq).await;
    }
    assert!(
        applied(&mut states, last_of(100, 100, 0.01)).await,
        "session A applied"
    );
    // Session B, a restarted controller: sequence from 1, stamped later.
    for seq in 1..=10 {
        let v = last_of(seq, 10, 0.02);
        put_stamped(&command, ctl, marked(v), seq, 2_000_000_000 + seq).await;
    }
    assert!(
        applied(&mut states, last_of(10, 10, 0.02)).await,
        "session B applied"
    );
    // Session A replayed, with sequence numbers above B's: stale (one at a time: the sim
    // reads the latest command once per period).
    for seq in 101..=103 {
        put_stamped(&command, ctl, marked(0.03), seq, 1_000_000_000 + seq).await;
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    // B goes on; no state in between showed the replayed torque.
    put_stamped(&command, ctl, marked(0.04), 11, 2_000_000_011).await;
    within(Duration::from_secs(10), async {
        loop {
            let t = states.recv().await.expect("state").1.measured_torque[2];
            assert_ne!(t, 0.03, "a replayed command was applied");
            if t == 0.04 {
                break;
            }
        }
    })
    .await
    .expect("session B goes on");
    let h = within(Duration::from_secs(10), async {
        loop {
            let (_, h) = health.recv().await.expect("health");
            if rejected_in(&h).is_some_and(|n| n >= 1) {
                break h;
            }
        }
    })
    .await
    .expect("health counts the replayed commands rejected");
    assert!(!h.detail.contains("stale 0"), "{}", h.detail);
    drop(sim);
}

/// (g) A 1e30 N push over the bus is rejected (counted in health), the sim keeps stepping; a
/// push within the cap is applied.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_absurd_disturbance_is_rejected_and_the_sim_steps_on() {
    let (node, endpoint, keys) = test_node().await;
    let (_s1, mut states) = node
        .subscribe_channel::<JointState>(&keys.joints_state(), 1 << 16)
        .await
        .expect("subscribe");
    let (_s2, mut health) = node
        .subscribe_channel::<Health>(&keys.health("sim", "left").expect("key"), 64)
        .await
        .expect("subscribe");
    let disturb = node
        .publisher::<handsync_proto::Disturbance>(&keys.sim_disturbance(), Qos::Reliable)
        .await
        .expect("publisher");
    let mut sim = spawn_sim(&endpoint, &["--scene", "cuboid", "--stepping", "realtime"]);
    within(DEFAULT_WAIT, states.recv())
        .await
        .expect("a first state");
    wait_until(DEFAULT_WAIT, async || disturb.has_subscribers().await)
        .await
        .expect("the sim subscribes to disturbances");
    let push = |f: f64| handsync_proto::Disturbance {
        kind: handsync_proto::DisturbanceKind::PushObject as i32,
        duration_s: 0.1,
        vector: Some(handsync_proto::Vec3 {
            x: f,
            y: 0.0,
            z: 0.0,
        }),
        ..Default::default()
    };
    disturb.put(push(1e30)).await.expect("put");
    disturb.put(push(1.0)).await.expect("put");
    let h = within(Duration::from_secs(10), async {
        loop {
            let (_, h) = health.recv().await.expect("health");
            if h.detail.contains("disturbances applied 1, rejected 1") {
                break h;
            }
        }
    })
    .await
    .expect("health: the 1e30 N push rejected, the 1 N push applied");
    assert_eq!(h.state, "running");
    let t0 = within(DEFAULT_WAIT, states.recv())
        .await
        .expect("states")
        .expect("open")
        .1;
    let t0 = sim_seconds(&t0.header);
    let later = within(Duration::from_secs(10), async {
        loop {
            let (_, js) = states.recv().await.expect("state");
            if sim_seconds(&js.header) > t0 + 0.5 {
                break js;
            }
        }
    })
    .await
    .expect("the sim steps on");
    assert!(later.position.iter().all(|q| q.is_finite()));
    assert!(sim.exited().expect("wait").is_none(), "the sim still runs");
    drop(sim);
}
