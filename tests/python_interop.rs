//! A Python client (PyPI eclipse-zenoh + protobuf, code generated from proto/ by grpcio-tools)
//! and the Rust side exchange handsync messages both ways over loopback zenoh.
//!
//! The Python interpreter is `HANDSYNC_PYTHON`, else `.venv/bin/python` (what `make test`
//! prepares). Without one the test fails with the command that sets it up.

use handsync_bus::testing::{DEFAULT_WAIT, listening_peer, wait_until, within};
use handsync_bus::{Keys, Node, NodeOptions, Qos};
use handsync_proto::{JointState, TaskGoal};
use std::path::PathBuf;
use std::process::Stdio;
use std::time::Duration;
use tokio::io::AsyncReadExt;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("HANDSYNC_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = repo().join(".venv/bin/python");
    assert!(
        venv.is_file(),
        "no Python with eclipse-zenoh: run `make setup-python` (or set HANDSYNC_PYTHON) before this test"
    );
    venv
}

fn script(name: &str) -> PathBuf {
    repo().join("examples/python").join(name)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn python_receives_and_decodes_rust_joint_states() {
    let (session, endpoint) = listening_peer().await.unwrap();
    let node = Node::with_session(session, "left", "interop", "rust", NodeOptions::default())
        .await
        .unwrap();
    let keys = Keys::new("left").unwrap();
    let mut child = tokio::process::Command::new(python())
        .arg(script("echo_joint_state.py"))
        .args([
            "--connect",
            &endpoint,
            "--count",
            "3",
            "--json",
            "--timeout",
            "60",
        ])
        .stdout(Stdio::piped())
        .kill_on_drop(true)
        .spawn()
        .expect("python starts");

    // The Python side announces itself with a liveliness token once subscribed.
    wait_until(Duration::from_secs(60), async || {
        handsync_bus::alive_services(node.session(), &keys, Duration::from_millis(300))
            .await
            .unwrap()
            .iter()
            .any(|(s, _)| s == "python")
    })
    .await
    .expect("the Python client comes up within 60 s");
    let publisher = node
        .publisher::<JointState>(&keys.joints_state(), Qos::Reliable)
        .await
        .unwrap();
    wait_until(DEFAULT_WAIT, async || publisher.has_subscribers().await)
        .await
        .unwrap();

    let mut out = child.stdout.take().unwrap();
    let sender = async {
        let mut i = 0u32;
        loop {
            let mut js = JointState {
                position: vec![0.0; 16],
                velocity: vec![0.0; 16],
                ..Default::default()
            };
            js.position[0] = 0.25 + f64::from(i);
            publisher.put(js).await.unwrap();
            i += 1;
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    };
    let status = within(Duration::from_secs(60), async {
        tokio::select! {
            s = child.wait() => s.unwrap(),
            _ = sender => unreachable!(),
        }
    })
    .await
    .expect("python exits after three messages");
    let mut text = String::new();
    out.read_to_string(&mut text).await.unwrap();
    assert!(status.success(), "python failed: {text}");
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3, "{text}");
    for l in &lines {
        assert_eq!(l["header"]["source"], "interop/rust");
        let q0 = l["position"][0].as_f64().unwrap();
        assert!((q0 - 0.25).fract().abs() < 1e-12, "position decoded: {q0}");
        assert_eq!(l["position"].as_array().unwrap().len(), 16);
    }
    node.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn rust_receives_and_decodes_python_task_goals() {
    let (session, endpoint) = listening_peer().await.unwrap();
    let node = Node::with_session(session, "left", "interop", "rust", NodeOptions::default())
        .await
        .unwrap();
    let keys = Keys::new("left").unwrap();
    let (_sub, mut rx) = node
        .subscribe_channel::<TaskGoal>(&keys.task_goal(), 16)
        .await
        .unwrap();
    let mut child = tokio::process::Command::new(python())
        .arg(script("publish_task_goal.py"))
        .args([
            "--connect",
            &endpoint,
            "--z",
            "0.42",
            "--name",
            "from-python",
            "--repeat",
            "600",
            "--period",
            "0.05",
        ])
        .kill_on_drop(true)
        .spawn()
        .expect("python starts");
    let (key, goal) = within(Duration::from_secs(60), async {
        tokio::select! {
            got = rx.recv() => got.expect("subscriber channel open"),
            status = child.wait() => panic!("the Python publisher exited early: {status:?}"),
        }
    })
    .await
    .expect("a goal within 60 s");
    assert_eq!(key, keys.task_goal());
    assert_eq!(goal.z_desired, 0.42);
    assert_eq!(goal.name, "from-python");
    let h = goal.header.expect("header");
    assert_eq!(h.source, "python/publish_task_goal");
    assert!(h.sequence >= 1 && h.stamp_ns > 0);
    let _ = child.kill().await;
    node.stop().await.unwrap();
}
