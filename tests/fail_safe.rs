//! The plant fails safe when the controller dies mid-grasp (issue 17, item 1), across the real
//! binaries on an isolated loopback bus: handsync-sim (realtime, 1 kHz, cuboid) and
//! handsync-controller (its built-in approach closes the fingers on the cuboid). Once the sim
//! has released the cuboid into the grasp, the controller is killed (SIGKILL: no last word);
//! the sim must apply zero torque within its `--command-timeout-ms` (5 ms) and hold it.
//!
//! Asserted: the plant's own figure, from the last valid command's arrival to the first
//! period with zero torque (its health detail), is at most 10 ms (the safety bound);
//! every joint state after that shows zero torque. Printed, not asserted: the interval in the
//! joint states' stamps (the state the last command answered → the first one showing zero
//! torque; it includes the controller's answer time), whether
//! the cuboid was held at the kill, and whether it falls out of the limp hand.
//!
//! The service binaries are looked up beside `handsync` (`cargo test --workspace` builds them
//! all) or in `HANDSYNC_BIN_DIR` (e.g. target/release); without them the test says SKIPPED.

mod support;
use support::{endpoint, linked, service};

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use handsync_bus::testing::{ServiceProcess, listening_peer, within};
use handsync_bus::{Node, NodeOptions};
use handsync_proto::v1 as pb;

fn spawn(bin: &Path, listen: &str, connect: &[&str], args: &[&str]) -> ServiceProcess {
    ServiceProcess::spawn(
        linked(bin, listen, connect, args)
            .env_remove("HANDSYNC_SIM_COMMAND_TIMEOUT_MS")
            .env(
                "RUST_LOG",
                std::env::var("FAILSAFE_LOG").unwrap_or_else(|_| "warn".into()),
            )
            .stdout(Stdio::null()),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// `command timeouts N (zero torque X ms after the last valid command)` in the sim's detail.
fn command_timeouts(h: &pb::Health) -> Option<(u64, f64)> {
    let rest = h.detail.split("command timeouts ").nth(1)?;
    let (n, rest) = rest.split_once(" (zero torque ")?;
    let ms = rest.split_once(" ms after")?.0;
    Some((n.parse().ok()?, ms.parse().ok()?))
}

fn distance(a: &pb::Vec3, b: &pb::Vec3) -> f64 {
    ((a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2)).sqrt()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn killing_the_controller_mid_grasp_zeroes_the_torque_at_the_plant_within_10_ms() {
    let (Some(sim_bin), Some(ctrl_bin)) = (service("sim"), service("controller")) else {
        eprintln!(
            "SKIPPED: handsync-sim / handsync-controller not built (cargo build --workspace --bins)"
        );
        return;
    };
    let (session, observer) = listening_peer().await.expect("observer peer");
    let node = Node::with_session(
        session,
        "left",
        "observer",
        "failsafe",
        NodeOptions::default(),
    )
    .await
    .unwrap();
    let keys = node.keys().clone();
    // Arrival times on this observer's clock, stamped in the subscriber callbacks.
    let (_c, mut commands) = {
        let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
        let sub = node
            .subscribe::<pb::TorqueCommand, _>(&keys.joints_command(), move |m, _| {
                let _ = tx.send((Instant::now(), m));
            })
            .await
            .unwrap();
        (sub, rx)
    };
    let (_s, mut states) = {
        let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
        let sub = node
            .subscribe::<pb::JointState, _>(&keys.joints_state(), move |m, _| {
                let _ = tx.send((Instant::now(), m));
            })
            .await
            .unwrap();
        (sub, rx)
    };
    let (_o, mut objects) = node
        .subscribe_channel::<pb::ObjectState>(&keys.object_state(), 1 << 16)
        .await
        .unwrap();
    let (_h, mut health) = node
        .subscribe_channel::<pb::Health>(&keys.health("sim", "left").unwrap(), 256)
        .await
        .unwrap();

    let (s, c) = (endpoint(), endpoint());
    let mut controller = spawn(&ctrl_bin, &c, &[&s, &observer], &["--status-every", "0"]);
    tokio::time::sleep(Duration::from_secs(1)).await;
    // Released 1 s after the first ACTIVE command once every fingertip touches it (at most 2 s
    // more): by 3.5 s of simulated time after the first command the cuboid is in the grasp.
    let mut sim = spawn(
        &sim_bin,
        &s,
        &[&c, &observer],
        &[
            "--scene",
            "cuboid",
            "--stepping",
            "realtime",
            "--release-after",
            "1",
            "--grip-wait",
            "2",
        ],
    );

    // Mid-grasp: 4.5 s of simulated time after the first ACTIVE command (≥ 1.5 s after the
    // release).
    let active_at = within(Duration::from_secs(60), async {
        loop {
            let (_, cmd) = commands.recv().await.expect("commands");
            if cmd.mode == pb::ControlMode::Active as i32 {
                break Instant::now();
            }
        }
    })
    .await
    .expect("the controller goes ACTIVE");
    let mut last_state_t = 0.0;
    let mut first_state_t = None;
    // (sequence, sim time) of every state seen, to look up the one the last command answered.
    let mut stamps: Vec<(u64, f64)> = Vec::new();
    within(Duration::from_secs(60), async {
        loop {
            let (at, js) = states.recv().await.expect("states");
            if at < active_at {
                continue;
            }
            let t = js.header.as_ref().map_or(0.0, |h| h.stamp_ns as f64 * 1e-9);
            stamps.push((js.header.as_ref().map_or(0, |h| h.sequence), t));
            let t0 = *first_state_t.get_or_insert(t);
            last_state_t = t;
            if t - t0 >= 4.5 {
                break;
            }
        }
    })
    .await
    .expect("4.5 s of simulated time after the first ACTIVE command");
    let (mut start, mut at_kill) = (None, None);
    while let Ok((_, o)) = objects.try_recv() {
        start = start.or(o.position);
        at_kill = o.position;
    }
    let (start, at_kill) = (
        start.expect("object states"),
        at_kill.expect("object states"),
    );
    let held = distance(&start, &at_kill);
    let mut last_command = None;
    while let Ok(c) = commands.try_recv() {
        last_command = Some(c);
    }

    controller
        .child()
        .start_kill()
        .expect("SIGKILL the controller");
    let _ = within(Duration::from_secs(5), controller.child().wait()).await;
    let killed = Instant::now();
    // One more simulated second with no controller.
    tokio::time::sleep(Duration::from_secs(1)).await;

    while let Ok((at, cmd)) = commands.try_recv() {
        last_command = Some((at, cmd));
    }
    let (last_at, last_cmd) = last_command.expect("commands arrived up to the kill");
    assert_eq!(
        last_cmd.mode,
        pb::ControlMode::Active as i32,
        "killed while ACTIVE (mid-grasp)"
    );
    // The sim's own stamps (simulated time; realtime: it follows the wall clock): from the
    // state the last command answered to the first state after it showing zero torque.
    let mut answered_t = stamps
        .iter()
        .find(|(seq, _)| *seq == last_cmd.state_sequence)
        .map(|(_, t)| *t);
    // Under load the sim may zero the torque for a late answer and then apply the (delayed)
    // last command once more: the stop that counts is the first zero after the last state
    // still showing torque.
    let mut after_answered: Vec<(f64, bool)> = Vec::new();
    while let Ok((_, js)) = states.try_recv() {
        let (seq, t) = js
            .header
            .as_ref()
            .map_or((0, 0.0), |h| (h.sequence, h.stamp_ns as f64 * 1e-9));
        if seq == last_cmd.state_sequence {
            answered_t = Some(t);
        }
        if seq > last_cmd.state_sequence {
            after_answered.push((t, js.measured_torque.iter().all(|&t| t == 0.0)));
        }
    }
    let answered_t = answered_t.expect("the state the last command answered");
    let last_torque_t = after_answered
        .iter()
        .filter(|(_, zero)| !zero)
        .map(|(t, _)| *t)
        .fold(answered_t, f64::max);
    let zero_t = after_answered
        .iter()
        .find(|(t, zero)| *zero && *t > last_torque_t)
        .map(|(t, _)| *t)
        .expect("a zero-torque joint state after the last command");
    let zero_states = after_answered.iter().filter(|(t, _)| *t >= zero_t).count();
    // Nothing applies torque again: every state after the stop is zero, and the last state
    // with torque is close to the last command (a delayed command, not a new one).
    let nonzero_after_zero = after_answered
        .iter()
        .filter(|(t, zero)| *t >= zero_t && !zero)
        .count();
    assert!(
        last_torque_t - answered_t <= 0.05,
        "torque applied {:.1} ms after the state the last command answered",
        (last_torque_t - answered_t) * 1e3
    );
    let observed_ms = (zero_t - answered_t) * 1e3;

    let mut after = None;
    while let Ok((_, o)) = objects.try_recv() {
        after = o.position;
    }
    let after = after.expect("object states after the kill");
    let fell = distance(&at_kill, &after);

    let since = Instant::now();
    let (firings, plant_ms) = within(Duration::from_secs(10), async {
        loop {
            let (_, h) = health.recv().await.expect("health");
            if since.elapsed() < Duration::from_millis(300) {
                continue;
            }
            if let Some((n, ms)) = command_timeouts(&h)
                && n >= 1
            {
                break (n, ms);
            }
        }
    })
    .await
    .expect("the sim's health counts the command timeout");
    eprintln!(
        "controller killed at sim t ≈ {last_state_t:.3} s (last command {:.1} ms before the kill \
         returned); plant: zero torque {plant_ms:.3} ms after the last valid command \
         ({firings} firing(s) in the run); joint-state stamps: state the last command answered → \
         first zero-torque state {observed_ms:.1} ms (at sim t = {zero_t:.3} s), then \
         {zero_states} zero-torque states; cuboid {:.1} mm from its start at the kill ({}), moved {:.1} mm \
         in the second after it: {}",
        killed.duration_since(last_at).as_secs_f64() * 1e3,
        held * 1e3,
        if held < 0.03 {
            "held"
        } else {
            "already dropped"
        },
        fell * 1e3,
        if held >= 0.03 {
            "no verdict, it had dropped before the kill"
        } else if fell > 0.03 {
            "it falls out of the limp hand"
        } else {
            "it stays in the hand"
        }
    );
    assert!(
        plant_ms <= 10.0,
        "zero torque at the plant {plant_ms} ms after the last command (bound 10 ms)"
    );
    assert_eq!(nonzero_after_zero, 0, "zero torque held with no controller");
    assert!(zero_states > 100, "{zero_states} zero-torque states in 1 s");

    let status = sim
        .terminate(Duration::from_secs(10))
        .await
        .expect("the sim exits on SIGTERM");
    assert!(status.success());
}
