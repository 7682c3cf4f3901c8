//! Headless Chromium opens the dashboard while fake services publish on an isolated bus:
//! every plot receives data, a stopped service shows as down, a job id or message carrying a
//! script runs nothing, and a screenshot is saved to `out/monitor-screenshot.png` (repository
//! root). Skips with a message when no Chromium is
//! installed, unless HANDSYNC_REQUIRE_CHROMIUM=1 (CI sets it) makes that a failure.
//! Chromium is driven over the DevTools protocol (Runtime.evaluate, Page.captureScreenshot).

mod support;

use base64::Engine;
use futures::{SinkExt, StreamExt};
use handsync_bus::testing::{DEFAULT_WAIT, within};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::process::Stdio;
use std::time::{Duration, Instant};
use support::*;
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio_tungstenite::tungstenite::Message;

const PLOTS: &[&str] = &[
    "err", "alpha", "tau", "kappa", "eta", "lambda", "normals", "pose", "loop",
];

fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("HANDSYNC_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    for dir in std::env::split_paths(&path) {
        for name in ["chromium", "chromium-browser", "google-chrome", "chrome"] {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// A DevTools connection attached to one page (flat session).
struct Cdp {
    ws: Ws,
    next: u64,
    session: Option<String>,
}

impl Cdp {
    async fn call(&mut self, method: &str, params: Value) -> Value {
        self.next += 1;
        let id = self.next;
        let mut msg = json!({ "id": id, "method": method, "params": params });
        if let Some(s) = &self.session {
            msg["sessionId"] = json!(s);
        }
        self.ws
            .send(Message::Text(msg.to_string().into()))
            .await
            .unwrap();
        within(DEFAULT_WAIT, async {
            loop {
                let m = self
                    .ws
                    .next()
                    .await
                    .expect("DevTools open")
                    .expect("DevTools message");
                if let Message::Text(t) = m {
                    let v: Value = serde_json::from_str(&t).unwrap();
                    if v["id"] == id {
                        assert!(v.get("error").is_none(), "{method}: {v}");
                        return v["result"].clone();
                    }
                }
            }
        })
        .await
        .unwrap_or_else(|_| panic!("DevTools answered {method} in time"))
    }

    async fn eval(&mut self, expr: &str) -> Value {
        let r = self
            .call(
                "Runtime.evaluate",
                json!({ "expression": expr, "returnByValue": true }),
            )
            .await;
        r["result"]["value"].clone()
    }
}

const PROBE: &str = r#"JSON.stringify({
  frames: Number(document.body.dataset.frames),
  points: Object.fromEntries([...document.querySelectorAll('canvas[data-plot]')].map(c => [c.dataset.plot, Number(c.dataset.points)])),
  services: Object.fromEntries([...document.querySelectorAll('#svc tbody tr')].map(r => [r.dataset.service, r.dataset.status])),
})"#;

async fn probe(cdp: &mut Cdp) -> Value {
    let s = cdp.eval(PROBE).await;
    serde_json::from_str(s.as_str().unwrap_or("{}")).unwrap_or(Value::Null)
}

async fn wait_page(
    cdp: &mut Cdp,
    limit: Duration,
    what: &str,
    pred: impl Fn(&Value) -> bool,
) -> Value {
    let t0 = Instant::now();
    loop {
        let p = probe(cdp).await;
        if pred(&p) {
            return p;
        }
        assert!(
            t0.elapsed() < limit,
            "page never showed {what} within {limit:?}: {p}"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn dashboard_in_headless_chromium() {
    let Some(browser) = chromium() else {
        if std::env::var("HANDSYNC_REQUIRE_CHROMIUM").is_ok_and(|v| v == "1") {
            panic!("HANDSYNC_REQUIRE_CHROMIUM=1 but no chromium on PATH (make setup installs it)");
        }
        eprintln!(
            "SKIPPED dashboard_in_headless_chromium: no chromium on PATH (apt-get install chromium, or set HANDSYNC_CHROMIUM)"
        );
        return;
    };
    let t_start = Instant::now();
    let (mut sessions, endpoints) = peers(2).await;
    let controller = fake_service(sessions.pop().unwrap(), "controller").await;
    let sim = fake_service(sessions.pop().unwrap(), "sim").await;
    let scene = publish_scene(&controller).await;
    let mut mon = spawn_monitor(&endpoints, Some(TOKEN)).await;

    let profile = std::env::temp_dir().join(format!("handsync-chromium-{}", std::process::id()));
    let mut chrome = tokio::process::Command::new(&browser)
        .args([
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--no-first-run",
            "--no-default-browser-check",
            "--hide-scrollbars",
            "--remote-debugging-port=0",
            "--window-size=1800,1300",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(format!("http://{}/", mon.http))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .kill_on_drop(true)
        .spawn()
        .expect("chromium starts");
    let mut lines = BufReader::new(chrome.stderr.take().unwrap()).lines();
    let devtools = within(Duration::from_secs(20), async {
        while let Ok(Some(l)) = lines.next_line().await {
            if let Some(url) = l.strip_prefix("DevTools listening on ") {
                return url.trim().to_string();
            }
        }
        panic!("chromium exited without a DevTools endpoint");
    })
    .await
    .expect("chromium announces DevTools in time");
    tokio::spawn(async move { while let Ok(Some(_)) = lines.next_line().await {} });

    let (ws, _) = tokio_tungstenite::connect_async(&devtools).await.unwrap();
    let mut cdp = Cdp {
        ws,
        next: 0,
        session: None,
    };
    let targets = cdp.call("Target.getTargets", json!({})).await;
    let page = targets["targetInfos"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["type"] == "page")
        .expect("a page target")["targetId"]
        .clone();
    let attached = cdp
        .call(
            "Target.attachToTarget",
            json!({ "targetId": page, "flatten": true }),
        )
        .await;
    cdp.session = Some(attached["sessionId"].as_str().unwrap().to_string());

    let p = wait_page(
        &mut cdp,
        Duration::from_secs(15),
        "data in every plot and both services up",
        |p| {
            p["frames"].as_u64().unwrap_or(0) >= 10
                && PLOTS
                    .iter()
                    .all(|k| p["points"][k].as_u64().unwrap_or(0) > 0)
                && p["services"]["sim/t1"] == "up"
                && p["services"]["controller/t1"] == "up"
        },
    )
    .await;
    eprintln!(
        "measured: page after {:.1} s: {p}",
        t_start.elapsed().as_secs_f64()
    );

    // Stored XSS through the bus: a job id carrying a script (dropped by the monitor: not a
    // plain name) and a good job whose message carries one (shown as text).
    let hostile = controller
        .publisher::<handsync_proto::v1::JobProgress>(
            &handsync_bus::segmenter::job_progress("x1").unwrap(),
            handsync_bus::Qos::Reliable,
        )
        .await
        .unwrap();
    let script = |n: u32| format!("<img src=x onerror=\"window.__xss={n}\">");
    for _ in 0..5 {
        for (id, message) in [(script(1), "id".to_string()), ("xss-msg".into(), script(2))] {
            let m = handsync_proto::v1::JobProgress {
                job_id: id,
                state: handsync_proto::v1::JobState::Running as i32,
                trials_total: 4,
                message,
                ..Default::default()
            };
            hostile
                .put_raw(prost::Message::encode_to_vec(&m))
                .await
                .unwrap();
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let shown = within(Duration::from_secs(10), async {
        loop {
            let v = cdp
                .eval(
                    r#"JSON.stringify({
  job: !!document.querySelector('#jobs [data-job="xss-msg"]'),
  xss: window.__xss === undefined ? null : window.__xss,
  imgs: document.querySelectorAll('#jobs img, #lab img').length,
  text: document.getElementById('jobs').textContent,
  ids: [...document.querySelectorAll('#jobs [data-job]')].map(d => d.dataset.job),
})"#,
                )
                .await;
            let v: Value = serde_json::from_str(v.as_str().unwrap_or("{}")).unwrap_or(Value::Null);
            if v["job"] == true {
                break v;
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
    })
    .await
    .expect("the job with the hostile message shows up");
    eprintln!("measured: hostile job strings on the page: {shown}");
    assert_eq!(shown["xss"], Value::Null, "a script from the bus ran");
    assert_eq!(shown["imgs"], 0, "bus text became markup");
    assert!(
        shown["text"]
            .as_str()
            .unwrap()
            .contains("<img src=x onerror="),
        "the hostile message is shown as text"
    );
    assert!(
        shown["ids"]
            .as_array()
            .unwrap()
            .iter()
            .all(|id| !id.as_str().unwrap().contains('<')),
        "the job id carrying a script is dropped"
    );

    sim.stop().await.unwrap();
    let t_stop = Instant::now();
    let p = wait_page(&mut cdp, Duration::from_secs(10), "sim down", |p| {
        p["services"]["sim/t1"] == "down"
    })
    .await;
    eprintln!(
        "measured: page shows sim down {:.0} ms after it stopped",
        t_stop.elapsed().as_secs_f64() * 1e3
    );
    assert_eq!(
        p["services"]["controller/t1"], "up",
        "only the stopped service goes down"
    );
    tokio::time::sleep(Duration::from_millis(500)).await; // a few more points in the plots

    let shot = cdp
        .call("Page.captureScreenshot", json!({ "format": "png" }))
        .await;
    let png = base64::engine::general_purpose::STANDARD
        .decode(shot["data"].as_str().unwrap())
        .unwrap();
    assert!(png.starts_with(b"\x89PNG"), "a PNG");
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../out");
    std::fs::create_dir_all(&out).unwrap();
    let path = out.join("monitor-screenshot.png");
    std::fs::write(&path, &png).unwrap();
    eprintln!(
        "screenshot: {} ({} bytes); test took {:.1} s",
        path.display(),
        png.len(),
        t_start.elapsed().as_secs_f64()
    );

    let _ = chrome.kill().await;
    let _ = std::fs::remove_dir_all(&profile);
    scene.abort();
    controller.stop().await.unwrap();
    mon.process
        .terminate(DEFAULT_WAIT)
        .await
        .expect("the monitor stops on SIGTERM");
}
