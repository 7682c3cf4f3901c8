//! Shared by the monitor's process tests: an isolated bus with fake services, the monitor
//! binary as a child process, and a tiny HTTP/1.1 client (loopback only, every wait bounded).

#![allow(dead_code)]

use handsync_bus::testing::{ServiceProcess, free_port, within};
use handsync_bus::{Keys, Node, NodeOptions, Qos};
use handsync_proto::v1 as pb;
use std::process::Stdio;
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};

pub const MONITOR: &str = env!("CARGO_BIN_EXE_handsync-monitor");
pub const HAND: &str = "left";
pub const TOKEN: &str = "test-operator-token";

/// A running monitor.
pub struct Monitor {
    pub process: ServiceProcess,
    pub http: String,
    pub metrics: String,
}

/// `n` loopback peers, each listening on its own port (peers do not route for each other, so
/// the monitor connects to every one of them).
pub async fn peers(n: usize) -> (Vec<zenoh::Session>, Vec<String>) {
    let (mut sessions, mut endpoints) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let (s, e) = handsync_bus::testing::listening_peer().await.unwrap();
        sessions.push(s);
        endpoints.push(e);
    }
    (sessions, endpoints)
}

/// Starts the monitor connected to `endpoints` only, on free ports; returns once the
/// dashboard listens.
pub async fn spawn_monitor(endpoints: &[String], token: Option<&str>) -> Monitor {
    let http = format!("127.0.0.1:{}", free_port().unwrap());
    let metrics = format!("127.0.0.1:{}", free_port().unwrap());
    let mut cmd = ServiceProcess::command(MONITOR);
    for e in endpoints {
        cmd.args(["--connect", e]);
    }
    cmd.args([
        "--hand",
        HAND,
        "--http",
        &http,
        "--metrics",
        &metrics,
        "--instance",
        "test",
    ])
    .env("HANDSYNC_ZENOH_LISTEN", "")
    .env_remove("HANDSYNC_MONITOR_TOKEN")
    .env_remove("HANDSYNC_METRICS")
    .env_remove("HANDSYNC_MONITOR_HTTP")
    .stdout(Stdio::null())
    .stderr(Stdio::inherit());
    if let Some(t) = token {
        cmd.env("HANDSYNC_MONITOR_TOKEN", t);
    }
    let m = Monitor {
        process: ServiceProcess::spawn(&mut cmd).expect("the monitor starts"),
        http,
        metrics,
    };
    within(Duration::from_secs(15), async {
        while tokio::net::TcpStream::connect(&m.http).await.is_err() {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    })
    .await
    .expect("the dashboard listens");
    m
}

/// One HTTP/1.1 request with `Connection: close`; returns (status, body).
pub async fn http(
    addr: &str,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: &str,
) -> (u16, String) {
    within(Duration::from_secs(10), async {
        let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
        let mut req = format!(
            "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Length: {}\r\n",
            body.len()
        );
        for (k, v) in headers {
            req.push_str(&format!("{k}: {v}\r\n"));
        }
        req.push_str("\r\n");
        req.push_str(body);
        s.write_all(req.as_bytes()).await.unwrap();
        let mut raw = Vec::new();
        s.read_to_end(&mut raw).await.unwrap();
        let text = String::from_utf8_lossy(&raw).into_owned();
        let status = text
            .split_whitespace()
            .nth(1)
            .and_then(|c| c.parse().ok())
            .unwrap_or(0);
        let body = text
            .split_once("\r\n\r\n")
            .map(|(_, b)| b.to_string())
            .unwrap_or_default();
        (status, body)
    })
    .await
    .expect("the HTTP request finishes")
}

/// The value of the first series of `name` whose labels contain `labels` in a Prometheus text.
pub fn metric(text: &str, name: &str, labels: &str) -> Option<f64> {
    text.lines()
        .filter(|l| l.starts_with(&format!("{name}{{")) && l.contains(labels))
        .find_map(|l| l.rsplit(' ').next()?.parse().ok())
}

/// A fake service: its node (liveliness + health every 200 ms).
pub async fn fake_service(session: zenoh::Session, service: &str) -> Node {
    Node::with_session(
        session,
        HAND,
        service,
        "t1",
        NodeOptions {
            health_period: Duration::from_millis(200),
        },
    )
    .await
    .unwrap()
}

pub fn telemetry(i: u64) -> pb::ControllerTelemetry {
    let s = (i as f64 * 0.05).sin();
    pb::ControllerTelemetry {
        z_coupling: 0.5 + 0.4 * s,
        z_desired: 1.0,
        fingers: handsync_bus::FINGERS
            .iter()
            .enumerate()
            .map(|(k, f)| pb::FingerTelemetry {
                finger: *f as i32,
                alpha: 0.5 + 0.1 * k as f64 * s,
                z: 0.5,
                tracking_error: 0.004 * (1.0 + s) + 0.001 * k as f64,
                stiffness: vec![0.15 * (1.0 - (-(i as f64) / 200.0).exp()), 0.11, 0.09, 0.05],
                torque: vec![0.1 * s, 0.05, -0.02, 0.01],
                coupled: true,
                ..Default::default()
            })
            .collect(),
        loop_time_us: 40.0 + 10.0 * s,
        period_jitter_us: if i.is_multiple_of(97) { 800.0 } else { 20.0 },
        deadline_misses: i / 97,
        cycles: i,
        mode: pb::ControlMode::Active as i32,
        controller: "coupled-adaptive".into(),
        kappa_star: vec![0.15, 0.12, 0.1, 0.05],
        ..Default::default()
    }
}

/// Publishes everything a dashboard plots from a "controller" node until aborted: telemetry at
/// 200 Hz, and at 10 Hz grasp plans, contacts, object state; one goal and one job progress.
pub async fn publish_scene(node: &Node) -> tokio::task::JoinHandle<()> {
    let k = Keys::new(HAND).unwrap();
    let tel = node
        .publisher::<pb::ControllerTelemetry>(&k.controller_telemetry(), Qos::Stream)
        .await
        .unwrap();
    let plan = node
        .publisher::<pb::GraspPlan>(&k.grasp_plan(), Qos::Reliable)
        .await
        .unwrap();
    let obj = node
        .publisher::<pb::ObjectState>(&k.object_state(), Qos::Stream)
        .await
        .unwrap();
    let goal = node
        .publisher::<pb::TaskGoal>(&k.task_goal(), Qos::Reliable)
        .await
        .unwrap();
    let job = node
        .publisher::<pb::JobProgress>(
            &handsync_bus::segmenter::job_progress("job-1").unwrap(),
            Qos::Reliable,
        )
        .await
        .unwrap();
    let mut contacts = Vec::new();
    for f in handsync_bus::FINGERS {
        contacts.push((
            f,
            node.publisher::<pb::ContactFrame>(&k.debug_contact(f), Qos::Stream)
                .await
                .unwrap(),
        ));
    }
    let v = |x: f64, y: f64, z: f64| Some(pb::Vec3 { x, y, z });
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(Duration::from_millis(5));
        for i in 0u64.. {
            tick.tick().await;
            let _ = tel.put(telemetry(i)).await;
            if i % 20 != 0 {
                continue;
            }
            let s = (i as f64 * 0.01).sin();
            let _ = plan
                .put(pb::GraspPlan {
                    status: pb::GraspStatus::ForceClosure as i32,
                    eta: 0.2 + 0.05 * s,
                    fingers: handsync_bus::FINGERS
                        .iter()
                        .map(|f| pb::FingerPlan {
                            finger: *f as i32,
                            lambda: v(1.0, 0.2 * s, -0.1),
                            coupled: true,
                            ..Default::default()
                        })
                        .collect(),
                    solve_time_us: 900.0,
                    ..Default::default()
                })
                .await;
            for (n, (f, p)) in contacts.iter().enumerate() {
                let a = n as f64 * 1.57;
                let _ = p
                    .put(pb::ContactFrame {
                        finger: *f as i32,
                        status: pb::ContactStatus::InContact as i32,
                        point: v(0.03 * a.cos(), 0.03 * a.sin(), 0.1),
                        normal: v(-a.cos(), -a.sin(), 0.0),
                        frame: "palm".into(),
                        force: 1.0,
                        ..Default::default()
                    })
                    .await;
            }
            let _ = obj
                .put(pb::ObjectState {
                    name: "cuboid".into(),
                    position: v(0.0, 0.002 * s, 0.1),
                    orientation: Some(pb::Quat {
                        w: (0.1 * s).cos(),
                        z: (0.1 * s).sin(),
                        ..Default::default()
                    }),
                    ..Default::default()
                })
                .await;
            if i % 200 == 0 {
                let _ = goal
                    .put(pb::TaskGoal {
                        name: "grasp".into(),
                        z_desired: 1.0,
                        object_target_position: v(0.0, 0.0, 0.1),
                        object_target_orientation: Some(pb::Quat {
                            w: 1.0,
                            ..Default::default()
                        }),
                        ..Default::default()
                    })
                    .await;
                let _ = job
                    .put(pb::JobProgress {
                        job_id: "job-1".into(),
                        state: pb::JobState::Running as i32,
                        trials_done: ((i / 200) % 10) as u32,
                        trials_total: 10,
                        best_log_likelihood: -1234.5,
                        message: "sweeping".into(),
                        ..Default::default()
                    })
                    .await;
            }
        }
    })
}
