//! The hardened bus of deploy/zenoh/hardened with a real zenohd: test secrets from
//! gen-secrets.sh, the tracked router.json5 (only its secrets folder and port rewritten for
//! the host), and client sessions opened the way every handsync binary opens them
//! (`--zenoh-config <client file>` → `BusConfig::to_zenoh`).
//!
//! Checked: TLS + user/password sessions work; only the controller's torque commands reach a
//! subscriber (sim's, grasp's and the dashboard's are dropped by the router's ACL); the
//! dashboard (user `monitor`) reads but cannot publish; a wrong password and a plain-TCP
//! client are refused.
//!
//! Needs zenohd (`make zenohd`: .deps/zenohd/bin/zenohd, or ZENOHD=path) and openssl; without
//! them it prints SKIPPED.

use handsync_bus::testing::{free_port, within};
use handsync_bus::{BusConfig, BusLayer, zenoh};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Duration;
use tokio::process::Command;

const HAND: &str = "handsync/left";

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn zenohd() -> Option<PathBuf> {
    let p = std::env::var_os("ZENOHD")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join(".deps/zenohd/bin/zenohd"));
    p.is_file().then_some(p)
}

/// A client session of `user` with its generated config, pointed at the test router.
async fn open_as(dir: &Path, user: &str, port: u16) -> Result<zenoh::Session, String> {
    let text = std::fs::read_to_string(dir.join(format!("clients/{user}.json5")))
        .map_err(|e| e.to_string())?;
    let path = dir.join(format!("{user}-local.json5"));
    std::fs::write(
        &path,
        text.replace("tls/router:7447", &format!("tls/localhost:{port}")),
    )
    .map_err(|e| e.to_string())?;
    open_file(&path).await
}

async fn open_file(path: &Path) -> Result<zenoh::Session, String> {
    let layer = BusLayer {
        zenoh_config: Some(path.to_path_buf()),
        ..Default::default()
    };
    let cfg = BusConfig::from_layers(BusLayer::default(), BusLayer::default(), layer)
        .and_then(|c| c.to_zenoh())
        .map_err(|e| e.to_string())?;
    match within(Duration::from_secs(10), async { zenoh::open(cfg).await }).await {
        Ok(Ok(s)) => Ok(s),
        Ok(Err(e)) => Err(e.to_string()),
        Err(e) => Err(e.to_string()),
    }
}

/// Payloads received on `key` by `session`.
async fn collect(
    session: &zenoh::Session,
    key: &str,
) -> (
    zenoh::pubsub::Subscriber<()>,
    std::sync::Arc<std::sync::Mutex<BTreeSet<String>>>,
) {
    let got = std::sync::Arc::new(std::sync::Mutex::new(BTreeSet::new()));
    let g = got.clone();
    let sub = session
        .declare_subscriber(key)
        .callback(move |s| {
            let text = String::from_utf8_lossy(&s.payload().to_bytes()).to_string();
            g.lock().unwrap().insert(text);
        })
        .await
        .unwrap();
    (sub, got)
}

/// Puts `payload` on `key` from each of `senders` every 100 ms until `marker`'s arrives in
/// `got` (or 10 s pass), then half a second more: what arrived by then.
async fn exchange(
    senders: &[(&zenoh::Session, &str)],
    key: &str,
    marker: &str,
    got: &std::sync::Mutex<BTreeSet<String>>,
) -> BTreeSet<String> {
    for _ in 0..100 {
        for (s, payload) in senders {
            s.put(key, payload.to_string()).await.unwrap();
        }
        if got.lock().unwrap().contains(marker) {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    got.lock().unwrap().clone()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hardened_router_lets_only_the_controller_command_torques() {
    let Some(zenohd) = zenohd() else {
        eprintln!("SKIPPED: no zenohd (make zenohd, or ZENOHD=path)");
        return;
    };
    if std::process::Command::new("openssl")
        .arg("version")
        .output()
        .is_err()
    {
        eprintln!("SKIPPED: no openssl to make the test certificates");
        return;
    }
    let dir = std::env::temp_dir().join(format!("handsync-hardened-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let secrets = Command::new("bash")
        .arg(repo().join("deploy/zenoh/hardened/gen-secrets.sh"))
        .arg(&dir)
        .arg(&dir)
        .output()
        .await
        .unwrap();
    assert!(
        secrets.status.success(),
        "gen-secrets.sh: {}",
        String::from_utf8_lossy(&secrets.stderr)
    );

    let port = free_port().unwrap();
    let router_cfg = std::fs::read_to_string(repo().join("deploy/zenoh/hardened/router.json5"))
        .unwrap()
        .replace("/etc/handsync/secrets", dir.to_str().unwrap())
        .replace("tls/0.0.0.0:7447", &format!("tls/127.0.0.1:{port}"));
    std::fs::write(dir.join("router.json5"), router_cfg).unwrap();
    let log = std::fs::File::create(dir.join("zenohd.log")).unwrap();
    let mut router = Command::new(&zenohd)
        .arg("--config")
        .arg(dir.join("router.json5"))
        .env("RUST_LOG", "info")
        .stdout(log.try_clone().unwrap())
        .stderr(log)
        .kill_on_drop(true)
        .spawn()
        .expect("start zenohd");
    let router_log = || std::fs::read_to_string(dir.join("zenohd.log")).unwrap_or_default();

    // The controller's session, retried while the router starts.
    let mut controller = None;
    for _ in 0..50 {
        if let Some(status) = router.try_wait().unwrap() {
            panic!("zenohd exited ({status}):\n{}", router_log());
        }
        if let Ok(s) = open_as(&dir, "controller", port).await {
            controller = Some(s);
            break;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    let controller = controller.unwrap_or_else(|| panic!("no TLS session:\n{}", router_log()));
    let sim = open_as(&dir, "sim", port).await.expect("sim session");
    let grasp = open_as(&dir, "grasp", port).await.expect("grasp session");
    let monitor = open_as(&dir, "monitor", port)
        .await
        .expect("monitor session");
    // The plant's subscriber in its own session: a session delivers its own puts locally,
    // without the router.
    let plant = open_as(&dir, "sim", port).await.expect("plant session");

    // Torque commands: only the controller's reach the plant.
    let cmd = format!("{HAND}/joints/command");
    let (_s1, got) = collect(&plant, &cmd).await;
    let arrived = exchange(
        &[
            (&monitor, "monitor"),
            (&grasp, "grasp"),
            (&sim, "sim"),
            (&controller, "controller"),
        ],
        &cmd,
        "controller",
        &got,
    )
    .await;
    assert_eq!(
        arrived,
        BTreeSet::from(["controller".to_string()]),
        "torque commands that reached the plant's subscriber:\n{}",
        router_log()
    );

    // The dashboard reads joint states ...
    let state = format!("{HAND}/joints/state");
    let (_s2, got) = collect(&monitor, &state).await;
    let arrived = exchange(&[(&sim, "state")], &state, "state", &got).await;
    assert!(
        arrived.contains("state"),
        "the dashboard read no joint state"
    );

    // ... and publishes nothing, while a service may publish a task goal.
    let goal = format!("{HAND}/task/goal");
    let (_s3, got) = collect(&controller, &goal).await;
    let arrived = exchange(
        &[(&monitor, "monitor"), (&grasp, "grasp")],
        &goal,
        "grasp",
        &got,
    )
    .await;
    assert_eq!(
        arrived,
        BTreeSet::from(["grasp".to_string()]),
        "task goals that arrived"
    );

    // A wrong password and a client without TLS are refused.
    let text = std::fs::read_to_string(dir.join("sim-local.json5")).unwrap();
    let pw_line = text
        .lines()
        .find(|l| l.contains("password"))
        .unwrap()
        .to_string();
    let bad = dir.join("bad-password.json5");
    std::fs::write(
        &bad,
        text.replace(
            &pw_line,
            r#"    auth: { usrpwd: { user: "sim", password: "not-the-password" } },"#,
        ),
    )
    .unwrap();
    let refused = open_file(&bad).await.err();
    eprintln!("a wrong password: refused with {refused:?}");
    assert!(refused.is_some(), "a wrong password opened a session");
    let plain = dir.join("plain-tcp.json5");
    std::fs::write(
        &plain,
        format!(
            r#"{{ mode: "client", connect: {{ endpoints: ["tcp/127.0.0.1:{port}"] }}, scouting: {{ multicast: {{ enabled: false }} }} }}"#
        ),
    )
    .unwrap();
    let refused = open_file(&plain).await.err();
    eprintln!("a plain-TCP client: refused with {refused:?}");
    assert!(refused.is_some(), "a plain-TCP client opened a session");

    for s in [controller, sim, grasp, monitor, plant] {
        let _ = s.close().await;
    }
    let _ = router.kill().await;
    let _ = std::fs::remove_dir_all(&dir);
}
