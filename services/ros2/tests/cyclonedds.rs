//! Through the real bridge, with a real DDS client nobody here wrote: CycloneDDS's Python
//! binding plays allegro_hand_ros2 (`tests/fixtures/fake_allegro.py`: `rt/joint_states` out,
//! `rt/<controller>/commands` in, its node announced on `ros_discovery_info`),
//! `zenoh-bridge-ros2dds` (deploy/ros2/build-bridge.sh) carries DDS ↔ zenoh, the real
//! `handsync-ros2` maps, and this test closes the loop on the handsync bus: every joint state
//! becomes a torque command equal to its positions. The script checks each command against
//! the state it answers (values and controller order) and measures the round trip.
//!
//! `handsync-ros2` runs as deployed: the hand's torque limits (±0.7 N·m: the echoed
//! positions stay below 0.5) and the 100 ms command timeout (a zero command it may send in a
//! pause is not a mismatch).
//!
//! Skipped, with a message, without the bridge (`HANDSYNC_ROS2_BRIDGE`, default
//! `.deps/ros2-bridge/bin/zenoh-bridge-ros2dds`; `make ros2-bridge`) or a Python with
//! `cyclonedds` (`HANDSYNC_CYCLONEDDS_PYTHON`, default `python3`; `make setup-cyclonedds`,
//! which `make test` runs and exports); with `HANDSYNC_REQUIRE_ROS2_BRIDGE=1` (CI sets it)
//! either missing is a failure instead.

use handsync_bus::Keys;
use handsync_bus::testing::{ServiceProcess, free_port, within};
use handsync_proto::v1 as pb;
use prost::Message as _;
use std::path::PathBuf;
use std::process::Stdio;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(30);
const CONTROLLER: &str = "allegro_hand_effort_controller";

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bridge() -> Option<PathBuf> {
    let p = std::env::var_os("HANDSYNC_ROS2_BRIDGE")
        .map(PathBuf::from)
        .unwrap_or_else(|| manifest().join("../../.deps/ros2-bridge/bin/zenoh-bridge-ros2dds"));
    p.is_file().then_some(p)
}

fn python() -> Option<String> {
    let py = std::env::var("HANDSYNC_CYCLONEDDS_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = std::process::Command::new(&py)
        .args(["-c", "import cyclonedds.domain"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    ok.then_some(py)
}

/// CycloneDDS on the loopback interface only, unicast discovery (no multicast needed).
const CYCLONEDDS_URI: &str = "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>40</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cyclonedds_driver_through_the_bridge_and_back() {
    let (Some(bridge), Some(py)) = (bridge(), python()) else {
        let why = "needs zenoh-bridge-ros2dds (make ros2-bridge, or HANDSYNC_ROS2_BRIDGE) and a python with cyclonedds (make setup-cyclonedds, or HANDSYNC_CYCLONEDDS_PYTHON)";
        assert!(
            !std::env::var("HANDSYNC_REQUIRE_ROS2_BRIDGE").is_ok_and(|v| v == "1"),
            "HANDSYNC_REQUIRE_ROS2_BRIDGE=1 but the test {why}: bridge {:?}, python {:?}",
            bridge(),
            python()
        );
        eprintln!("SKIPPED: {why}");
        return;
    };
    // The bridge is the zenoh router (as deployed): handsync-ros2 and this test connect to it,
    // and it routes between them (peers do not forward for each other).
    let endpoint = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let keys = Keys::new("left").unwrap();
    let domain = 100 + std::process::id() % 100;
    let dir = std::env::temp_dir().join(format!("handsync-ros2-cyclone-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let config = dir.join("bridge.json5");
    std::fs::write(
        &config,
        format!(
            r#"{{ mode: "router", listen: {{ endpoints: ["{endpoint}"] }},
                 scouting: {{ multicast: {{ enabled: false }} }},
                 plugins: {{ ros2dds: {{ domain: {domain} }} }} }}"#
        ),
    )
    .unwrap();
    let bridge_log = std::fs::File::create(dir.join("bridge.log")).unwrap();
    let mut bridge_proc = tokio::process::Command::new(&bridge)
        .arg("-c")
        .arg(&config)
        .env("CYCLONEDDS_URI", CYCLONEDDS_URI)
        .env("RUST_LOG", "info,zenoh=warn,zenoh_plugin_ros2dds=debug")
        .stdout(bridge_log.try_clone().unwrap())
        .stderr(bridge_log)
        .stdin(Stdio::null())
        .kill_on_drop(true)
        .spawn()
        .unwrap();

    // This test's session: a client of the bridge's router.
    let mut zc = zenoh::Config::default();
    zc.insert_json5("mode", r#""client""#).unwrap();
    zc.insert_json5("connect/endpoints", &format!(r#"["{endpoint}"]"#))
        .unwrap();
    zc.insert_json5("scouting/multicast/enabled", "false")
        .unwrap();
    let session = within(LIMIT, async {
        loop {
            if let Ok(s) = zenoh::open(zc.clone()).await {
                break s;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    })
    .await
    .unwrap();
    let mut cmd = ServiceProcess::command(env!("CARGO_BIN_EXE_handsync-ros2"));
    cmd.args(["--connect", &endpoint, "--hand", "left", "--instance", "t"])
        .arg("--no-frames");
    let mut svc = ServiceProcess::spawn(&mut cmd).unwrap();
    svc.wait_alive(&session, &keys, "ros2", "t", LIMIT)
        .await
        .unwrap();

    // The echo: each handsync joint state back as a torque command equal to its positions.
    let states = session
        .declare_subscriber(keys.joints_state())
        .await
        .unwrap();
    let echo_session = session.clone();
    let command_key = keys.joints_command();
    let echo = tokio::spawn(async move {
        let mut n = 0u64;
        while let Ok(s) = states.recv_async().await {
            let Ok(js) = pb::JointState::decode(&*s.payload().to_bytes()) else {
                continue;
            };
            let cmd = pb::TorqueCommand {
                torque: js.position,
                mode: pb::ControlMode::Active as i32,
                ..Default::default()
            };
            let _ = echo_session.put(&command_key, cmd.encode_to_vec()).await;
            n += 1;
        }
        n
    });

    let out = within(
        Duration::from_secs(90),
        tokio::process::Command::new(&py)
            .arg(manifest().join("tests/fixtures/fake_allegro.py"))
            .args([&domain.to_string(), CONTROLLER, "12", "50"])
            .env("CYCLONEDDS_URI", CYCLONEDDS_URI)
            .stdin(Stdio::null())
            .kill_on_drop(true)
            .output(),
    )
    .await
    .unwrap()
    .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "fake_allegro.py: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let sent = report["sent"].as_u64().unwrap();
    let received = report["received"].as_u64().unwrap();
    let mut rtt: Vec<f64> = report["rtt_ms"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v.as_f64())
        .collect();
    rtt.sort_by(f64::total_cmp);
    let log = std::fs::read_to_string(dir.join("bridge.log")).unwrap_or_default();
    assert_eq!(report["mismatches"], 0, "commands that answer no state");
    assert!(
        received * 2 >= sent && received > 0,
        "{received} of {sent} states came back as commands; bridge log:\n{log}"
    );
    eprintln!(
        "cyclonedds round trip (DDS → bridge → handsync-ros2 → bus echo → handsync-ros2 → bridge → DDS): {received}/{sent} states came back; rtt ms p50 {:.2} p90 {:.2} p99 {:.2} max {:.2}",
        percentile(&rtt, 0.5),
        percentile(&rtt, 0.9),
        percentile(&rtt, 0.99),
        rtt[rtt.len() - 1]
    );

    echo.abort();
    assert!(
        svc.terminate(Duration::from_secs(10))
            .await
            .unwrap()
            .success()
    );
    let _ = bridge_proc.start_kill();
    let _ = bridge_proc.wait().await;
    let _ = std::fs::remove_dir_all(&dir);
}
