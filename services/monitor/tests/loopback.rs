//! The monitor binary on an isolated loopback bus: fake services publish, the test reads the
//! WebSocket, the HTTP API and the metrics endpoint, sends operator commands, stops a service.

mod support;

use futures::{SinkExt, StreamExt};
use handsync_bus::Keys;
use handsync_bus::testing::{DEFAULT_WAIT, within};
use handsync_proto::v1 as pb;
use serde_json::Value;
use std::time::{Duration, Instant};
use support::*;
use tokio_tungstenite::tungstenite::Message;

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

async fn next_json(ws: &mut Ws) -> Value {
    loop {
        let m = within(DEFAULT_WAIT, ws.next())
            .await
            .expect("a WebSocket message in time")
            .expect("the stream is open")
            .expect("a valid message");
        if let Message::Text(t) = m {
            return serde_json::from_str(&t).expect("JSON");
        }
    }
}

/// Reads frames until `pred` holds (bounded).
async fn frame_where(ws: &mut Ws, limit: Duration, pred: impl Fn(&Value) -> bool) -> Value {
    let t0 = Instant::now();
    loop {
        let f = next_json(ws).await;
        if f["type"] == "frame" && pred(&f) {
            return f;
        }
        assert!(
            t0.elapsed() < limit,
            "no frame matched within {limit:?}; last: {f}"
        );
    }
}

fn service_status(f: &Value, name: &str) -> Option<String> {
    f["services"]
        .as_array()?
        .iter()
        .find(|s| s["name"] == name)
        .and_then(|s| s["status"].as_str().map(String::from))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn dashboard_streams_the_bus_accepts_commands_and_exports_metrics() {
    let (mut sessions, endpoints) = peers(3).await;
    let probe = sessions.pop().unwrap();
    let controller = fake_service(sessions.pop().unwrap(), "controller").await;
    let sim = fake_service(sessions.pop().unwrap(), "sim").await;
    let scene = publish_scene(&controller).await;
    let keys = Keys::new(HAND).unwrap();
    let goals = probe.declare_subscriber(keys.task_goal()).await.unwrap();
    let dists = probe
        .declare_subscriber(keys.sim_disturbance())
        .await
        .unwrap();

    let mut mon = spawn_monitor(&endpoints, Some(TOKEN)).await;
    let (mut ws, _) = within(
        DEFAULT_WAIT,
        tokio_tungstenite::connect_async(format!("ws://{}/ws", mon.http)),
    )
    .await
    .unwrap()
    .expect("the WebSocket opens");
    let hello = next_json(&mut ws).await;
    assert_eq!(hello["type"], "hello");
    assert_eq!(hello["hand"], HAND);
    // A page of another origin may not open it (the dashboard's own page may).
    {
        use tokio_tungstenite::tungstenite::client::IntoClientRequest;
        let url = format!("ws://{}/ws", mon.http);
        for (origin, ok) in [
            ("http://evil.example".to_string(), false),
            (format!("http://{}", mon.http), true),
        ] {
            let mut req = url.as_str().into_client_request().unwrap();
            req.headers_mut().insert("origin", origin.parse().unwrap());
            let r = within(DEFAULT_WAIT, tokio_tungstenite::connect_async(req))
                .await
                .unwrap();
            match r {
                Ok(_) => assert!(ok, "{origin} opened the WebSocket"),
                Err(tokio_tungstenite::tungstenite::Error::Http(resp)) => {
                    assert!(!ok, "{origin} refused");
                    assert_eq!(resp.status(), 403);
                }
                Err(e) => panic!("{origin}: {e}"),
            }
        }
    }
    assert_eq!(hello["commands"], true);

    // Data flows: controller telemetry folded into ticks, plans, contacts, object, jobs, health.
    let f = frame_where(&mut ws, Duration::from_secs(15), |f| {
        f["controller"]["samples"].as_u64().unwrap_or(0) > 0
            && !f["grasp"].is_null()
            && !f["object"]["goal"].is_null()
            && !f["contacts"][3].is_null()
            && f["jobs"].as_array().is_some_and(|j| !j.is_empty())
            && service_status(f, "sim/t1").as_deref() == Some("up")
            && service_status(f, "controller/t1").as_deref() == Some("up")
    })
    .await;
    let c = &f["controller"];
    assert_eq!(c["law"], "coupled-adaptive");
    assert_eq!(c["kappa_star"][0], 0.15, "κ* as the controller reported it");
    assert_eq!(c["fingers"].as_array().unwrap().len(), 4);
    assert!(
        c["fingers"][0]["err_max"].as_f64().unwrap() >= c["fingers"][0]["err"].as_f64().unwrap()
    );
    assert_eq!(f["grasp"]["status"], "force-closure");
    assert_eq!(f["contacts"][3]["origin"], "debug/contact");
    assert!(f["object"]["pos_err_mm"].as_f64().unwrap() < 5.0);
    assert_eq!(f["jobs"][0]["id"], "job-1");

    // Downsampling: ~200 Hz telemetry in, ~20 frames/s out.
    let t0 = Instant::now();
    let (mut n, mut samples) = (0u64, 0u64);
    while t0.elapsed() < Duration::from_secs(2) {
        let f = next_json(&mut ws).await;
        n += 1;
        samples += f["controller"]["samples"].as_u64().unwrap_or(0);
    }
    let secs = t0.elapsed().as_secs_f64();
    eprintln!(
        "measured: {:.1} frames/s carrying {:.0} telemetry messages/s",
        n as f64 / secs,
        samples as f64 / secs
    );
    assert!(n as f64 / secs <= 30.0, "frames are downsampled");
    assert!(
        samples > 2 * n,
        "several telemetry messages fold into one frame"
    );

    // The latest frame over plain HTTP too.
    let (s, body) = http(&mon.http, "GET", "/api/frame", &[], "").await;
    assert_eq!(s, 200);
    assert_eq!(
        serde_json::from_str::<Value>(&body).unwrap()["type"],
        "frame"
    );

    // Commands: refused without the token, published with it.
    let goal = r#"{"name":"rotate","z_desired":0.6}"#;
    let (s, _) = http(&mon.http, "POST", "/api/goal", &[], goal).await;
    assert_eq!(s, 401);
    let (s, _) = http(
        &mon.http,
        "POST",
        "/api/goal",
        &[("Authorization", "Bearer wrong-token-x")],
        goal,
    )
    .await;
    assert_eq!(s, 401);
    let bearer = format!("Bearer {TOKEN}");
    let auth = [
        ("Authorization", bearer.as_str()),
        ("Content-Type", "application/json"),
    ];
    let (s, body) = http(&mon.http, "POST", "/api/goal", &auth, goal).await;
    assert_eq!(s, 202, "{body}");
    let got = loop {
        let sample = within(DEFAULT_WAIT, goals.recv_async())
            .await
            .unwrap()
            .unwrap();
        let g = handsync_bus::decode::<pb::TaskGoal>(&sample.payload().to_bytes()).unwrap();
        if g.name == "rotate" {
            break g;
        }
    };
    assert_eq!(got.z_desired, 0.6);
    assert!(got.header.unwrap().source.starts_with("monitor/"));
    let (s, _) = http(
        &mon.http,
        "POST",
        "/api/disturbance",
        &auth,
        r#"{"kind":"block_finger","finger":"thumb","duration_s":1}"#,
    )
    .await;
    assert_eq!(s, 202);
    let sample = within(DEFAULT_WAIT, dists.recv_async())
        .await
        .unwrap()
        .unwrap();
    let d = handsync_bus::decode::<pb::Disturbance>(&sample.payload().to_bytes()).unwrap();
    assert_eq!(d.kind, pb::DisturbanceKind::BlockFinger as i32);
    assert_eq!(d.finger, pb::Finger::Thumb as i32);
    let (s, body) = http(
        &mon.http,
        "POST",
        "/api/disturbance",
        &auth,
        r#"{"kind":"explode"}"#,
    )
    .await;
    assert_eq!(s, 400);
    assert!(body.contains("unknown disturbance kind"));

    // Garbage on a watched key is counted, never fatal.
    let raw = probe
        .declare_publisher(keys.controller_telemetry())
        .await
        .unwrap();
    for _ in 0..3 {
        raw.put(vec![0xffu8, 0xff, 0xff]).await.unwrap();
    }
    frame_where(&mut ws, Duration::from_secs(10), |f| {
        f["bus"]["dropped"].as_u64().unwrap_or(0) >= 3
    })
    .await;

    // Metrics: the monitor's per-key counters and its own gauges.
    let (s, text) = http(&mon.metrics, "GET", "/metrics", &[], "").await;
    assert_eq!(s, 200);
    let tel_key = format!("key=\"{}\"", keys.controller_telemetry());
    let received = metric(&text, "handsync_messages_received_total", &tel_key).unwrap();
    assert!(received > 100.0, "telemetry counted: {received}");
    assert!(metric(&text, "handsync_decode_errors_total", &tel_key).unwrap() >= 3.0);
    assert_eq!(
        metric(&text, "handsync_monitor_ws_clients", "service=\"monitor\""),
        Some(1.0)
    );
    assert!(metric(&text, "handsync_monitor_commands_total", "").unwrap() >= 2.0);
    assert!(metric(&text, "handsync_monitor_commands_refused_total", "").unwrap() >= 3.0);
    assert!(metric(&text, "handsync_monitor_services_up", "").unwrap() >= 2.0);
    assert!(metric(&text, "handsync_monitor_grasp_eta", "").unwrap() > 0.1);

    // A stopped service shows as down.
    sim.stop().await.unwrap();
    let t_stop = Instant::now();
    frame_where(&mut ws, Duration::from_secs(10), |f| {
        service_status(f, "sim/t1").as_deref() == Some("down")
    })
    .await;
    eprintln!(
        "measured: sim shown down {:.0} ms after it stopped",
        t_stop.elapsed().as_secs_f64() * 1e3
    );

    let _ = ws.send(Message::Close(None)).await;
    scene.abort();
    controller.stop().await.unwrap();
    mon.process
        .terminate(DEFAULT_WAIT)
        .await
        .expect("the monitor stops on SIGTERM");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn without_a_token_the_monitor_is_read_only() {
    let (_hub, endpoints) = peers(1).await;
    let mut mon = spawn_monitor(&endpoints, None).await;
    let (s, body) = http(&mon.http, "GET", "/api/hello", &[], "").await;
    assert_eq!(s, 200);
    assert!(body.contains("\"commands\":false"), "{body}");
    for path in ["/api/goal", "/api/disturbance"] {
        let (s, body) = http(
            &mon.http,
            "POST",
            path,
            &[("Authorization", "Bearer anything-at-all")],
            r#"{"kind":"clear"}"#,
        )
        .await;
        assert_eq!(s, 403, "{path}: {body}");
        assert!(body.contains("read-only"));
    }
    let (s, _) = http(&mon.http, "GET", "/", &[], "").await;
    assert_eq!(s, 200);
    mon.process
        .terminate(DEFAULT_WAIT)
        .await
        .expect("the monitor stops on SIGTERM");
}
