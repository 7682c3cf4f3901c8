//! The `handsync` binary as a user runs it: `bus echo`, `bus ping`, and the launcher.

use handsync_bus::testing::{DEFAULT_WAIT, free_port, listening_peer, wait_until, within};
use handsync_bus::{Keys, Node, NodeOptions, Qos};
use handsync_proto::JointState;
use std::path::PathBuf;
use std::process::Stdio;
use std::time::Duration;
use tokio::io::AsyncReadExt;
use tokio::process::Command;

const HANDSYNC: &str = env!("CARGO_BIN_EXE_handsync");

async fn output(
    mut child: tokio::process::Child,
    limit: Duration,
) -> (std::process::ExitStatus, String, String) {
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let (mut o, mut e) = (String::new(), String::new());
    let status = within(limit, async {
        let (s, _, _) = tokio::join!(
            child.wait(),
            out.read_to_string(&mut o),
            err.read_to_string(&mut e)
        );
        s.unwrap()
    })
    .await
    .expect("the command finishes in time");
    (status, o, e)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bus_echo_prints_decoded_messages_and_survives_garbage() {
    let (session, endpoint) = listening_peer().await.unwrap();
    let node = Node::with_session(session, "left", "test", "t1", NodeOptions::default())
        .await
        .unwrap();
    let keys = Keys::new("left").unwrap();
    let child = Command::new(HANDSYNC)
        .args([
            "--connect",
            &endpoint,
            "bus",
            "echo",
            &keys.joints_state(),
            "--count",
            "3",
            "--json",
            "--timeout",
            "30",
        ])
        .env("HANDSYNC_ZENOH_LISTEN", "")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .kill_on_drop(true)
        .spawn()
        .unwrap();
    let publisher = node
        .publisher::<JointState>(&keys.joints_state(), Qos::Reliable)
        .await
        .unwrap();
    wait_until(Duration::from_secs(20), async || {
        publisher.has_subscribers().await
    })
    .await
    .unwrap();
    publisher.put_raw(vec![0xff, 0xfe, 0xfd]).await.unwrap();
    for i in 0..2 {
        let mut js = JointState {
            position: vec![0.0; 16],
            velocity: vec![0.0; 16],
            ..Default::default()
        };
        js.position[15] = 1.5 + f64::from(i);
        publisher.put(js).await.unwrap();
    }
    let (status, out, err) = output(child, Duration::from_secs(30)).await;
    assert!(status.success(), "echo failed: {err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 3, "{out}");
    assert!(
        lines[0].contains("not a valid handsync.v1.JointState"),
        "{}",
        lines[0]
    );
    let v: serde_json::Value = serde_json::from_str(lines[2]).unwrap();
    assert_eq!(v["type"], "handsync.v1.JointState");
    assert_eq!(v["message"]["position"][15], 2.5);
    assert!(err.contains("1 could not be decoded"), "{err}");
    node.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bus_ping_measures_round_trips() {
    let child = Command::new(HANDSYNC)
        .args(["bus", "ping", "--count", "50", "--warmup", "5"])
        .env("HANDSYNC_ZENOH_CONNECT", "")
        .env("HANDSYNC_ZENOH_LISTEN", "")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .kill_on_drop(true)
        .spawn()
        .unwrap();
    let (status, out, err) = output(child, Duration::from_secs(60)).await;
    assert!(status.success(), "ping failed: {err}");
    let row = out
        .lines()
        .find(|l| l.starts_with("rtt"))
        .unwrap_or_else(|| panic!("no rtt row: {out}"));
    let cols: Vec<f64> = row
        .split_whitespace()
        .skip(1)
        .map(|c| c.parse().unwrap())
        .collect();
    assert_eq!(cols[0], 50.0, "{row}");
    assert!(cols[1] > 0.0 && cols[1] <= cols[3], "p50 ≤ p99: {row}");
}

/// A folder holding a `handsync-<name>` service: a script running `handsync … bus pong`,
/// which announces itself as service "pong" and stops on SIGTERM.
fn fake_services(name: &str, body: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("handsync-bin-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("handsync-{name}"));
    std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    dir
}

/// Runs `handsync demo --services <services> --duration <seconds>` with the fake services
/// folder, on its own rendezvous port.
async fn demo(
    bin: &PathBuf,
    services: &str,
    seconds: &str,
) -> (std::process::ExitStatus, String, String) {
    let rendezvous = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let child = Command::new(HANDSYNC)
        .args([
            "--listen",
            &rendezvous,
            "demo",
            "--services",
            services,
            "--duration",
            seconds,
        ])
        .env("HANDSYNC_BIN_DIR", bin)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .kill_on_drop(true)
        .spawn()
        .unwrap();
    output(child, DEFAULT_WAIT * 6).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn demo_launcher_starts_supervises_and_stops_services() {
    let bin = fake_services("pong", &format!("exec {HANDSYNC} \"$@\" bus pong"));
    let (status, out, err) = demo(&bin, "pong,absent", "2").await;
    assert!(status.success(), "demo failed:\n{out}\n{err}");
    assert!(out.contains("started pong"), "{out}");
    assert!(out.contains("absent is not built"), "{out}");
    assert!(out.contains("all 1 services alive"), "{out}");
    assert!(out.contains("stopped 1 services cleanly"), "{out}");
    let _ = std::fs::remove_dir_all(bin);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn demo_launcher_reports_a_service_that_dies_at_start() {
    let bin = fake_services("crashy", "echo 'crashy: cannot start' >&2; exit 3");
    let (status, _out, err) = demo(&bin, "crashy", "5").await;
    assert!(!status.success());
    assert!(err.contains("[crashy] crashy: cannot start"), "{err}");
    assert!(err.contains("crashy exited during start-up"), "{err}");
    let _ = std::fs::remove_dir_all(bin);
}

/// SIGTERM while the launcher waits out a restart back-off stops it (the signal listener
/// lives across the whole supervision; one made anew each pass missed it): a service that
/// runs 4 s then exits 1 is restarted after 500 ms, and the TERM sent as that back-off
/// begins ends the launcher cleanly instead of it restarting on until it gives up.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_during_a_restart_backoff_stops_the_launcher() {
    use tokio::io::{AsyncBufReadExt, BufReader};
    // Service "pong" (what `bus pong` announces), in a folder of its own.
    let bin = std::env::temp_dir().join(format!("handsync-bin-{}-flaky", std::process::id()));
    std::fs::create_dir_all(&bin).unwrap();
    let script = bin.join("handsync-pong");
    std::fs::write(
        &script,
        format!("#!/bin/sh\ntimeout 4 {HANDSYNC} \"$@\" bus pong\nexit 1\n"),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    let rendezvous = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let mut child = Command::new(HANDSYNC)
        .args(["--listen", &rendezvous, "demo", "--services", "pong"])
        .args(["--duration", "60"])
        .env("HANDSYNC_BIN_DIR", &bin)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .kill_on_drop(true)
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut seen = Vec::new();
    within(Duration::from_secs(30), async {
        while let Ok(Some(l)) = err.next_line().await {
            let hit = l.contains("restart 1 in");
            seen.push(l);
            if hit {
                return;
            }
        }
        panic!("the launcher ended before restarting: {seen:#?}");
    })
    .await
    .unwrap_or_else(|_| panic!("no restart within 30 s: {seen:#?}"));
    assert!(handsync_bus::testing::sigterm(&child));
    let mut stdout = child.stdout.take().unwrap();
    let (mut out, mut rest) = (String::new(), String::new());
    let status = within(Duration::from_secs(20), async {
        let rest_lines = async {
            while let Ok(Some(l)) = err.next_line().await {
                rest.push_str(&l);
                rest.push('\n');
            }
        };
        let (s, _, _) = tokio::join!(child.wait(), stdout.read_to_string(&mut out), rest_lines);
        s.unwrap()
    })
    .await
    .expect("the launcher stops within 20 s of SIGTERM");
    assert!(
        out.contains("signal received, stopping"),
        "stdout:\n{out}\nstderr:\n{}\n{rest}",
        seen.join("\n")
    );
    assert!(
        !rest.contains("restart 2 in"),
        "restarted on after SIGTERM:\n{rest}"
    );
    assert!(status.success(), "{status}\n{out}\n{rest}");
    let _ = std::fs::remove_dir_all(bin);
}
