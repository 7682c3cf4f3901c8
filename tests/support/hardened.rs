//! What the tests of the hardened bus share (tests/hardened_bus.rs, tests/hardened_sites.rs):
//! zenohd and openssl or a SKIPPED line, test secrets from gen-secrets.sh, a zenohd started on
//! a config text, client sessions opened the way every handsync binary opens them (a client
//! config file, `--zenoh-config <file>` → `BusConfig::to_zenoh`), counting subscribers,
//! answering queryables, and every wait bounded by [`STEP`].
//!
//! Included by each test with `#[path = "support/hardened.rs"] mod hardened;`; each uses a part.
#![allow(dead_code)]

use handsync_bus::testing::{free_port, within};
use handsync_bus::{BusConfig, BusLayer, Keys, segmenter, zenoh};
use handsync_proto::v1::Finger;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::process::Command;

/// Every service and host identity of gen-secrets.sh.
pub const IDENTITIES: [&str; 8] = [
    "sim",
    "tactile",
    "grasp",
    "controller",
    "segmenter",
    "monitor",
    "lab",
    "observer",
];

/// The bound on any one step.
pub const STEP: Duration = Duration::from_secs(10);

/// A loopback port free for both TCP and UDP (QUIC listens on UDP; TCP is tried with it).
pub fn free_tcp_udp_port() -> u16 {
    for _ in 0..50 {
        let port = free_port().unwrap();
        if std::net::UdpSocket::bind(("127.0.0.1", port)).is_ok() {
            return port;
        }
    }
    panic!("no loopback port free for both TCP and UDP in 50 tries");
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn zenohd() -> Option<PathBuf> {
    let p = std::env::var_os("ZENOHD")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join(".deps/zenohd/bin/zenohd"));
    p.is_file().then_some(p)
}

/// zenohd (`make zenohd`: .deps/zenohd/bin/zenohd, or ZENOHD=path) when it and openssl are
/// there; otherwise `None` after printing SKIPPED, or a panic with HANDSYNC_REQUIRE_ZENOHD=1
/// (as in CI).
pub fn tools() -> Option<PathBuf> {
    let required = std::env::var("HANDSYNC_REQUIRE_ZENOHD").is_ok_and(|v| v == "1");
    let skip = |why: &str| {
        assert!(!required, "HANDSYNC_REQUIRE_ZENOHD=1 but {why}");
        eprintln!("SKIPPED: {why}");
    };
    let Some(zenohd) = zenohd() else {
        skip("no zenohd (make zenohd, or ZENOHD=path)");
        return None;
    };
    if std::process::Command::new("openssl")
        .arg("version")
        .output()
        .is_err()
    {
        skip("no openssl to make the test certificates");
        return None;
    }
    Some(zenohd)
}

/// `fut`, or a panic naming `what` after [`STEP`].
pub async fn bounded<T>(what: &str, fut: impl IntoFuture<Output = T>) -> T {
    match within(STEP, fut.into_future()).await {
        Ok(v) => v,
        Err(e) => panic!("{what}: {e}"),
    }
}

/// Runs `cmd` to completion within [`STEP`]; panics with its stderr unless it succeeded.
pub async fn command_ok(what: &str, cmd: &mut Command) -> std::process::Output {
    let out = bounded(what, cmd.output()).await.unwrap();
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A fresh folder for one test's files: the temp dir's `handsync-<kind>-<pid>-<name>`.
pub fn test_dir(kind: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("handsync-{kind}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Test secrets in `dir`: `gen-secrets.sh <dir> <dir>/%u` (each folder seen where it lies),
/// with `env` set.
pub async fn gen_secrets(dir: &Path, env: &[(&str, &str)]) {
    let mut cmd = Command::new("bash");
    cmd.arg(repo().join("deploy/zenoh/hardened/gen-secrets.sh"))
        .arg(dir)
        .arg(dir.join("%u"));
    for (k, v) in env {
        cmd.env(k, v);
    }
    command_ok("gen-secrets.sh", &mut cmd).await;
}

/// `text` with `from` replaced by `to`; panics unless `from` is in it (a rewrite of a tracked
/// or generated config that silently did nothing would test something else).
pub fn rewrite(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "no {from:?} to rewrite in:\n{text}");
    text.replace(from, to)
}

/// `identity`'s generated client config (gen-secrets.sh), connecting to `endpoint` instead of
/// `quic/router:7447`: its text.
pub fn client_config(dir: &Path, identity: &str, endpoint: &str) -> String {
    let generated = std::fs::read_to_string(dir.join(identity).join("client.json5")).unwrap();
    rewrite(&generated, "quic/router:7447", endpoint)
}

/// The password gen-secrets.sh gave `user` in `users` (a users.txt).
pub fn password(users: &Path, user: &str) -> String {
    let text = std::fs::read_to_string(users).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{user}:")))
        .unwrap_or_else(|| panic!("no {user} in {}", users.display()))
        .to_string()
}

/// A session with the client config `text`, written in `dir` as `<name>-local.json5` and
/// opened as the binaries open theirs; the error as text.
pub async fn open_text(dir: &Path, name: &str, text: &str) -> Result<zenoh::Session, String> {
    let path = dir.join(format!("{name}-local.json5"));
    std::fs::write(&path, text).map_err(|e| e.to_string())?;
    let layer = BusLayer {
        zenoh_config: Some(path),
        ..Default::default()
    };
    let cfg = BusConfig::from_layers(BusLayer::default(), BusLayer::default(), layer)
        .and_then(|c| c.to_zenoh())
        .map_err(|e| e.to_string())?;
    match within(STEP, async { zenoh::open(cfg).await }).await {
        Ok(Ok(s)) => Ok(s),
        Ok(Err(e)) => Err(e.to_string()),
        Err(e) => Err(e.to_string()),
    }
}

/// A zenohd started on a config text: `<dir>/<name>.json5`, its output in `<dir>/<name>.log`.
pub struct Zenohd {
    pub dir: PathBuf,
    pub name: String,
    process: tokio::process::Child,
}

impl Zenohd {
    pub fn spawn(zenohd: &Path, dir: &Path, name: &str, config: &str) -> Zenohd {
        let cfg = dir.join(format!("{name}.json5"));
        std::fs::write(&cfg, config).unwrap();
        let log = std::fs::File::create(dir.join(format!("{name}.log"))).unwrap();
        let process = Command::new(zenohd)
            .arg("--config")
            .arg(&cfg)
            .env("RUST_LOG", "info")
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .kill_on_drop(true)
            .spawn()
            .expect("start zenohd");
        Zenohd {
            dir: dir.to_path_buf(),
            name: name.to_string(),
            process,
        }
    }

    pub fn log(&self) -> String {
        std::fs::read_to_string(self.dir.join(format!("{}.log", self.name))).unwrap_or_default()
    }

    /// Waits (50 tries, 200 ms apart) until a session with the client config `text` opens,
    /// i.e. the router is up; closes it. Panics with the router's log if zenohd exited or no
    /// session opened.
    pub async fn wait_up(&mut self, client: &str, text: &str) {
        for _ in 0..50 {
            if let Some(status) = self.process.try_wait().unwrap() {
                panic!(
                    "zenohd {} exited ({status}; one built without transport_quic? `make \
                     zenohd` rebuilds it):\n{}",
                    self.name,
                    self.log()
                );
            }
            if let Ok(s) = open_text(&self.dir, client, text).await {
                let _ = within(STEP, s.close().into_future()).await;
                return;
            }
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
        panic!(
            "no session with zenohd {} (a zenohd without transport_quic? `make zenohd` \
             rebuilds it):\n{}",
            self.name,
            self.log()
        );
    }

    pub async fn kill(mut self) {
        let _ = within(STEP, self.process.kill()).await;
    }
}

/// What a subscriber received: payload → count.
pub type Received = Arc<Mutex<BTreeMap<String, usize>>>;

/// A subscriber on `key` in `session` counting payloads.
pub async fn counting(
    session: &zenoh::Session,
    key: &str,
) -> (zenoh::pubsub::Subscriber<()>, Received) {
    let got: Received = Default::default();
    let g = got.clone();
    let sub = bounded(
        "declare a subscriber",
        session
            .declare_subscriber(key.to_string())
            .callback(move |s| {
                let text = String::from_utf8_lossy(&s.payload().to_bytes()).to_string();
                *g.lock().unwrap().entry(text).or_default() += 1;
            }),
    )
    .await
    .unwrap();
    (sub, got)
}

/// Every key family of `Keys` (one concrete key each, hand `left`) with the identities the
/// router lets publish it.
pub fn key_owners() -> Vec<(String, Vec<&'static str>)> {
    let k = Keys::new("left").unwrap();
    let mut v: Vec<(String, Vec<&'static str>)> = vec![
        (k.joints_state(), vec!["sim"]),
        (k.joints_command(), vec!["controller"]),
        (k.tactile_raw(Finger::Index), vec!["sim"]),
        (k.contact(Finger::Thumb), vec!["tactile"]),
        (k.debug_contact(Finger::Middle), vec!["sim"]),
        (k.debug_teacher(), vec!["sim"]),
        (k.object_state(), vec!["sim"]),
        (k.grasp_plan(), vec!["grasp"]),
        // A put, not a query, on the queryable's key.
        (k.grasp_solve(), vec![]),
        (k.task_goal(), vec!["monitor", "lab"]),
        (k.task_plan(), vec![]),
        (k.controller_telemetry(), vec!["controller"]),
        (k.sim_disturbance(), vec!["monitor"]),
        (k.sim_wrist(), vec!["lab"]),
        (k.lab_status(), vec!["lab"]),
        (k.bus_ping(), vec!["observer"]),
        (k.bus_pong(), vec!["observer"]),
        (segmenter::job_progress("j1").unwrap(), vec!["segmenter"]),
        (segmenter::job_result("j1").unwrap(), vec![]),
        (segmenter::jobs_submit(), vec![]),
    ];
    // Health: each service only its own (the host tools publish none).
    for id in IDENTITIES.iter().filter(|i| **i != "observer") {
        v.push((k.health(id, "t1").unwrap(), vec![*id]));
    }
    v
}

/// A queryable on `key` in `session` that counts the queries it gets and replies `answer`.
pub async fn serving(
    session: &zenoh::Session,
    key: &str,
    answer: &str,
) -> (zenoh::query::Queryable<()>, Arc<Mutex<usize>>) {
    let n = Arc::new(Mutex::new(0));
    let c = n.clone();
    let answer = answer.to_string();
    let rt = tokio::runtime::Handle::current();
    let declared = key.to_string();
    let q = bounded(
        "declare a queryable",
        session
            .declare_queryable(key.to_string())
            .callback(move |q| {
                *c.lock().unwrap() += 1;
                // On its own key, as a worker does; a wildcard queryable on the query's.
                let key = match declared.contains('*') {
                    true => q.key_expr().to_string(),
                    false => declared.clone(),
                };
                let answer = answer.clone();
                rt.spawn(async move {
                    let _ = within(STEP, q.reply(key, answer).into_future()).await;
                });
            }),
    )
    .await
    .unwrap();
    (q, n)
}

/// The replies (payloads) to one query of `key` from `session`.
pub async fn ask(session: &zenoh::Session, key: &str) -> Vec<String> {
    let replies = bounded(
        "query",
        session
            .get(key.to_string())
            .target(zenoh::query::QueryTarget::All)
            .timeout(Duration::from_secs(2)),
    )
    .await
    .unwrap();
    let mut out = Vec::new();
    while let Ok(Ok(r)) = within(STEP, replies.recv_async()).await {
        match r.result() {
            Ok(s) => out.push(String::from_utf8_lossy(&s.payload().to_bytes()).to_string()),
            Err(e) => out.push(format!(
                "error {}",
                String::from_utf8_lossy(&e.payload().to_bytes())
            )),
        }
    }
    out.sort();
    out
}

/// The keys of the liveliness tokens under `key` that `session` sees.
pub async fn alive(session: &zenoh::Session, key: &str) -> Vec<String> {
    let replies = bounded(
        "liveliness query",
        session
            .liveliness()
            .get(key.to_string())
            .timeout(Duration::from_secs(2)),
    )
    .await
    .unwrap();
    let mut seen = Vec::new();
    while let Ok(Ok(r)) = within(STEP, replies.recv_async()).await {
        if let Ok(sample) = r.result() {
            seen.push(sample.key_expr().to_string());
        }
    }
    seen.sort();
    seen
}

/// A session the router refused (not one that failed on its own configuration).
pub fn assert_refused(refused: &Option<String>, what: &str) {
    match refused {
        Some(e) if e.contains("Unable to connect") => {}
        Some(e) => panic!("{what}: failed, but not at the router: {e}"),
        None => panic!("{what} opened a session"),
    }
}

/// A certificate `CN=<cn>` with extendedKeyUsage `eku` signed by another CA (made here, in
/// `dir`), in `<dir>/client.pem` and `<dir>/client-key.pem`: a well-formed end-entity
/// certificate whose only fault is its issuer.
pub async fn foreign_certificate(dir: &Path, cn: &str, eku: &str) -> (PathBuf, PathBuf) {
    std::fs::create_dir_all(dir).unwrap();
    let (ca, ca_key) = (dir.join("ca.pem"), dir.join("ca-key.pem"));
    let (csr, ext) = (dir.join("client.csr"), dir.join("client.ext"));
    let (cert, key) = (dir.join("client.pem"), dir.join("client-key.pem"));
    let new_key = [
        "-nodes",
        "-newkey",
        "ec",
        "-pkeyopt",
        "ec_paramgen_curve:P-256",
    ];
    command_ok(
        "openssl: another CA",
        Command::new("openssl")
            .args(["req", "-x509", "-new", "-days", "1"])
            .args(new_key)
            .args(["-subj", "/CN=another test CA"])
            .args(["-addext", "basicConstraints=critical,CA:TRUE"])
            .args(["-addext", "keyUsage=critical,keyCertSign,cRLSign"])
            .arg("-keyout")
            .arg(&ca_key)
            .arg("-out")
            .arg(&ca),
    )
    .await;
    command_ok(
        "openssl: a request",
        Command::new("openssl")
            .args(["req", "-new"])
            .args(new_key)
            .arg("-subj")
            .arg(format!("/CN={cn}"))
            .arg("-keyout")
            .arg(&key)
            .arg("-out")
            .arg(&csr),
    )
    .await;
    std::fs::write(
        &ext,
        format!(
            "basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature\n\
             extendedKeyUsage={eku}\nsubjectAltName=DNS:{cn}\n"
        ),
    )
    .unwrap();
    command_ok(
        "openssl: sign",
        Command::new("openssl")
            .args(["x509", "-req", "-days", "1", "-set_serial", "1"])
            .arg("-in")
            .arg(&csr)
            .arg("-CA")
            .arg(&ca)
            .arg("-CAkey")
            .arg(&ca_key)
            .arg("-extfile")
            .arg(&ext)
            .arg("-out")
            .arg(&cert),
    )
    .await;
    (cert, key)
}
