//! The launcher: starts service binaries as child processes on one bus, supervises them
//! (restarts a crashed one with back-off, a bounded number of times) and stops them cleanly
//! (SIGTERM, then SIGKILL after a grace period).

use anyhow::{Context, Result, anyhow, bail};
use handsync_bus::cli::BusArgs;
use handsync_bus::{BusConfig, BusLayer, Keys};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, Command};

/// The services `handsync demo` starts, in start order.
pub const DEMO_SERVICES: &[&str] = &["sim", "tactile", "grasp", "controller", "monitor"];

/// One service to run.
#[derive(Debug, Clone)]
pub struct ServiceSpec {
    /// Short name (`sim`); the binary is `handsync-<name>`.
    pub name: String,
    /// Extra arguments for this service.
    pub args: Vec<String>,
}

/// Where service binaries live: `HANDSYNC_BIN_DIR`, else beside the running executable.
pub fn bin_dir() -> Result<PathBuf> {
    if let Some(d) = std::env::var_os("HANDSYNC_BIN_DIR") {
        return Ok(PathBuf::from(d));
    }
    let exe = std::env::current_exe().context("locating the handsync executable")?;
    exe.parent()
        .map(Path::to_path_buf)
        .ok_or_else(|| anyhow!("executable has no parent folder"))
}

/// The path of service `name`'s binary, if it was built.
pub fn service_binary(name: &str) -> Result<Option<PathBuf>> {
    handsync_bus::check_part(name)?;
    let p = bin_dir()?.join(format!("handsync-{name}"));
    Ok(p.is_file().then_some(p))
}

/// Supervision settings.
#[derive(Debug, Clone)]
pub struct LaunchOptions {
    /// Run this long, then stop everything (None: until Ctrl-C/SIGTERM).
    pub duration: Option<Duration>,
    /// How long to wait for every service's liveliness token.
    pub startup_timeout: Duration,
    /// Restarts allowed per service before the launcher gives up.
    pub max_restarts: u32,
    /// Grace period between SIGTERM and SIGKILL.
    pub stop_grace: Duration,
    /// Print the controller's tracking error as it goes.
    pub print_telemetry: bool,
    /// The monitor's dashboard URL, printed once every service is alive (when it started).
    pub dashboard: Option<String>,
}

impl Default for LaunchOptions {
    fn default() -> Self {
        Self {
            duration: None,
            startup_timeout: Duration::from_secs(30),
            max_restarts: 3,
            stop_grace: Duration::from_secs(5),
            print_telemetry: true,
            dashboard: None,
        }
    }
}

struct Running {
    spec: ServiceSpec,
    child: Child,
    restarts: u32,
    started: Instant,
}

/// How the launch ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LaunchReport {
    /// Services that were started.
    pub started: Vec<String>,
    /// Services asked for but not built.
    pub missing: Vec<String>,
    /// Restarts performed.
    pub restarts: u32,
    /// Services that exited non-zero when stopped.
    pub unclean: Vec<String>,
}

/// Starts `services` on a bus whose rendezvous the launcher itself listens on, runs them
/// until the duration passes or a signal arrives, then stops them.
pub async fn launch(
    bus: &BusConfig,
    services: Vec<ServiceSpec>,
    opts: LaunchOptions,
) -> Result<LaunchReport> {
    let rendezvous = bus
        .layer
        .listen
        .as_ref()
        .and_then(|l| l.first().cloned())
        .unwrap_or_else(|| handsync_bus::DEFAULT_RENDEZVOUS.to_string());
    let mut own = bus.clone();
    own.layer.listen = Some(vec![rendezvous.clone()]);
    own.layer.connect.get_or_insert_with(Vec::new);
    let session = zenoh::open(own.to_zenoh()?).await.map_err(|e| {
        anyhow!("the launcher could not listen on {rendezvous} ({e}); is another demo or a zenohd using it? Pick another with --listen")
    })?;
    let keys = Keys::new(&bus.hand)?;
    let child_layer = BusLayer {
        hand: Some(bus.hand.clone()),
        connect: Some(vec![rendezvous.clone()]),
        zenoh_config: bus.layer.zenoh_config.clone(),
        ..Default::default()
    };
    println!(
        "handsync launcher: bus rendezvous {rendezvous}, hand {}",
        bus.hand
    );

    let mut report = LaunchReport {
        started: vec![],
        missing: vec![],
        restarts: 0,
        unclean: vec![],
    };
    let mut running = Vec::new();
    for spec in services {
        match service_binary(&spec.name)? {
            Some(bin) => {
                let child = spawn(&bin, &spec, &child_layer)?;
                println!("  started {} (pid {})", spec.name, child.id().unwrap_or(0));
                report.started.push(spec.name.clone());
                running.push(Running {
                    spec,
                    child,
                    restarts: 0,
                    started: Instant::now(),
                });
            }
            None => {
                println!(
                    "  {} is not built (no handsync-{} in {}): skipped",
                    spec.name,
                    spec.name,
                    bin_dir()?.display()
                );
                report.missing.push(spec.name);
            }
        }
    }

    let _telemetry = if opts.print_telemetry {
        Some(print_telemetry(&session, &keys).await?)
    } else {
        None
    };
    let expected: BTreeSet<String> = report.started.iter().cloned().collect();
    wait_alive(
        &session,
        &keys,
        &expected,
        opts.startup_timeout,
        &mut running,
    )
    .await?;
    println!(
        "handsync launcher: all {} services alive; Ctrl-C stops them",
        expected.len()
    );
    if let Some(url) = opts
        .dashboard
        .as_ref()
        .filter(|_| expected.contains("monitor"))
    {
        println!("handsync launcher: dashboard at {url}");
    }

    let deadline = opts.duration.map(|d| tokio::time::Instant::now() + d);
    let outcome = supervise(&mut running, &child_layer, &opts, deadline, &mut report).await;
    stop_all(&mut running, opts.stop_grace, &mut report).await;
    let _ = session.close().await;
    outcome?;
    println!(
        "handsync launcher: stopped {} services cleanly{}",
        report.started.len() - report.unclean.len(),
        if report.unclean.is_empty() {
            String::new()
        } else {
            format!("; unclean: {:?}", report.unclean)
        }
    );
    Ok(report)
}

fn spawn(bin: &Path, spec: &ServiceSpec, layer: &BusLayer) -> Result<Child> {
    let mut cmd = Command::new(bin);
    cmd.args(BusArgs::to_child_args(layer))
        .args(&spec.args)
        // One metrics port per process: an inherited HANDSYNC_METRICS would collide.
        .env_remove("HANDSYNC_METRICS")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .kill_on_drop(true);
    let mut child = cmd
        .spawn()
        .with_context(|| format!("starting {}", bin.display()))?;
    for (stream, is_err) in [
        (child.stdout.take().map(either_out), false),
        (child.stderr.take().map(either_err), true),
    ] {
        if let Some(s) = stream {
            let name = spec.name.clone();
            tokio::spawn(async move {
                let mut lines = BufReader::new(s).lines();
                while let Ok(Some(l)) = lines.next_line().await {
                    if is_err {
                        eprintln!("[{name}] {l}");
                    } else {
                        println!("[{name}] {l}");
                    }
                }
            });
        }
    }
    Ok(child)
}

type Stream = std::pin::Pin<Box<dyn tokio::io::AsyncRead + Send>>;
fn either_out(s: tokio::process::ChildStdout) -> Stream {
    Box::pin(s)
}
fn either_err(s: tokio::process::ChildStderr) -> Stream {
    Box::pin(s)
}

async fn wait_alive(
    session: &zenoh::Session,
    keys: &Keys,
    expected: &BTreeSet<String>,
    timeout: Duration,
    running: &mut [Running],
) -> Result<()> {
    let t0 = Instant::now();
    loop {
        let alive = handsync_lab::service::alive_names(session, keys).await?;
        let missing: Vec<&String> = expected.difference(&alive).collect();
        if missing.is_empty() {
            return Ok(());
        }
        for r in running.iter_mut() {
            if let Ok(Some(status)) = r.child.try_wait() {
                bail!("{} exited during start-up ({status})", r.spec.name);
            }
        }
        if t0.elapsed() > timeout {
            bail!("services not alive after {timeout:?}: {missing:?}");
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

async fn supervise(
    running: &mut [Running],
    layer: &BusLayer,
    opts: &LaunchOptions,
    deadline: Option<tokio::time::Instant>,
    report: &mut LaunchReport,
) -> Result<()> {
    let mut tick = tokio::time::interval(Duration::from_millis(200));
    // One signal listener for the whole supervision, restart back-offs included: a stream
    // made anew each pass misses a signal that arrives between two passes.
    let shutdown = handsync_bus::cli::shutdown_signal();
    tokio::pin!(shutdown);
    let stopping = || println!("handsync launcher: signal received, stopping");
    loop {
        tokio::select! {
            _ = tick.tick() => {},
            _ = &mut shutdown => { stopping(); return Ok(()) },
        }
        if deadline.is_some_and(|d| tokio::time::Instant::now() >= d) {
            println!("handsync launcher: duration reached, stopping");
            return Ok(());
        }
        for r in running.iter_mut() {
            if let Ok(Some(status)) = r.child.try_wait() {
                if r.restarts >= opts.max_restarts {
                    bail!(
                        "{} exited ({status}) and was restarted {} times already: giving up",
                        r.spec.name,
                        r.restarts
                    );
                }
                // Back-off grows with the restarts; a service that ran a minute is forgiven.
                if r.started.elapsed() > Duration::from_secs(60) {
                    r.restarts = 0;
                }
                r.restarts += 1;
                report.restarts += 1;
                let backoff = Duration::from_millis(250 * (1 << r.restarts.min(4)));
                eprintln!(
                    "handsync launcher: {} exited ({status}); restart {} in {backoff:?}",
                    r.spec.name, r.restarts
                );
                tokio::select! {
                    _ = tokio::time::sleep(backoff) => {},
                    _ = &mut shutdown => { stopping(); return Ok(()) },
                }
                let bin = service_binary(&r.spec.name)?
                    .ok_or_else(|| anyhow!("{} binary vanished", r.spec.name))?;
                r.child = spawn(&bin, &r.spec, layer)?;
                r.started = Instant::now();
            }
        }
    }
}

async fn stop_all(running: &mut [Running], grace: Duration, report: &mut LaunchReport) {
    for r in running.iter_mut().rev() {
        handsync_bus::sigterm(&r.child);
    }
    for r in running.iter_mut().rev() {
        match tokio::time::timeout(grace, r.child.wait()).await {
            Ok(Ok(status)) if status.success() => {}
            Ok(Ok(status)) => {
                eprintln!("handsync launcher: {} stopped with {status}", r.spec.name);
                report.unclean.push(r.spec.name.clone());
            }
            _ => {
                eprintln!(
                    "handsync launcher: {} ignored SIGTERM for {grace:?}: killed",
                    r.spec.name
                );
                let _ = r.child.kill().await;
                report.unclean.push(r.spec.name.clone());
            }
        }
    }
}

/// Subscriptions of the once-a-second status line.
pub struct TelemetryPrint {
    _subs: Vec<zenoh::pubsub::Subscriber<()>>,
}

async fn print_telemetry(session: &zenoh::Session, keys: &Keys) -> Result<TelemetryPrint> {
    use handsync_proto::{ContactFrame, ControllerTelemetry, ObjectState};
    use prost::Message;
    use std::sync::{Arc, Mutex};
    // The grasp judged with the lab's criteria, as the compose test judges it.
    let grasp = Arc::new(Mutex::new(handsync_lab::service::HandOverGrasp::default()));
    let (g_obj, g_contact, g_print) = (grasp.clone(), grasp.clone(), grasp);
    let objects = session
        .declare_subscriber(keys.object_state())
        .callback(move |s| {
            if let (Ok(m), Ok(mut g)) =
                (ObjectState::decode(&*s.payload().to_bytes()), g_obj.lock())
            {
                g.object(&m);
            }
        })
        .await
        .map_err(|e| anyhow!("{e}"))?;
    let contacts = session
        .declare_subscriber(keys.debug_contact_all())
        .callback(move |s| {
            if let (Ok(m), Ok(mut g)) = (
                ContactFrame::decode(&*s.payload().to_bytes()),
                g_contact.lock(),
            ) {
                g.contact(&m);
            }
        })
        .await
        .map_err(|e| anyhow!("{e}"))?;
    let last = std::sync::Mutex::new(Instant::now() - Duration::from_secs(10));
    let telemetry = session
        .declare_subscriber(keys.controller_telemetry())
        .callback(move |s| {
            let Ok(mut last) = last.lock() else { return };
            if last.elapsed() < Duration::from_secs(1) {
                return;
            }
            *last = Instant::now();
            if let Ok(t) = ControllerTelemetry::decode(&*s.payload().to_bytes()) {
                let errs: Vec<String> = t.fingers.iter().map(|f| format!("{:.1}", f.tracking_error * 1e3)).collect();
                let alphas: Vec<String> = t.fingers.iter().map(|f| format!("{:.2}", f.alpha)).collect();
                let judged = g_print.lock().map(|g| g.judge.summary()).unwrap_or_default();
                println!(
                    "controller: z^c {:.3} (z^d {:.2})  α [{}]  {judged}  tracking error mm [{}]  loop {:.0} µs  misses {}",
                    t.z_coupling,
                    t.z_desired,
                    alphas.join(" "),
                    errs.join(" "),
                    t.loop_time_us,
                    t.deadline_misses
                );
            }
        })
        .await
        .map_err(|e| anyhow!("{e}"))?;
    Ok(TelemetryPrint {
        _subs: vec![objects, contacts, telemetry],
    })
}

/// `handsync run <service> [args]`: runs one service binary in the foreground with the bus
/// arguments given, forwarding SIGINT/SIGTERM to it.
/// On the embedded default (no `--connect`, no zenoh config file), `handsync run <service>`
/// hosts the rendezvous the service connects to, as the demo launcher does, so that
/// `handsync bus echo` and other default peers find it. When the rendezvous is already taken
/// (a demo or another `run` is up) the service simply joins that one: `None`.
pub async fn host_rendezvous(bus: &BusConfig) -> Option<zenoh::Session> {
    if bus.layer.connect.is_some() || bus.layer.zenoh_config.is_some() {
        return None;
    }
    let mut own = bus.clone();
    own.layer.listen = Some(vec![handsync_bus::DEFAULT_RENDEZVOUS.to_string()]);
    own.layer.connect = Some(Vec::new());
    zenoh::open(own.to_zenoh().ok()?).await.ok()
}

pub async fn run_one(name: &str, bus_layer: &BusLayer, args: &[String]) -> Result<i32> {
    let bin = service_binary(name)?.ok_or_else(|| {
        anyhow!("service {name:?} is not built: no handsync-{name} in {} (build it with cargo build --workspace --bins)", bin_dir().map(|d| d.display().to_string()).unwrap_or_default())
    })?;
    // Installed before the spawn: a SIGTERM from then on reaches the child.
    let shutdown = handsync_bus::cli::shutdown_signal();
    let mut child = Command::new(&bin)
        .args(BusArgs::to_child_args(bus_layer))
        .args(args)
        .kill_on_drop(true)
        .spawn()
        .with_context(|| format!("starting {}", bin.display()))?;
    let status = tokio::select! {
        s = child.wait() => s?,
        _ = shutdown => {
            handsync_bus::sigterm(&child);
            match tokio::time::timeout(Duration::from_secs(5), child.wait()).await {
                Ok(s) => s?,
                Err(_) => { child.kill().await?; child.wait().await? }
            }
        }
    };
    Ok(status.code().unwrap_or(1))
}
