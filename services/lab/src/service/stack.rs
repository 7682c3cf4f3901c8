//! The services of one trial as child processes on the runner's bus: tactile, grasp and the
//! sim first (alive before anything moves), then the controller, whose first ACTIVE command
//! starts the sim's hand-over countdown.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use handsync_bus::{Keys, alive_services};
use tokio::process::{Child, Command};

use super::binaries::Binaries;
use super::error::RunError;
use super::trial_run::TrialSpec;
use crate::protocol::Controller;

/// How the sim advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stepping {
    /// One control period per answered joint state: deterministic, as fast as the machine.
    Lockstep,
    /// Wall-clock periods.
    Realtime,
}

impl Stepping {
    /// Its name on the command line (`lockstep`, `realtime`).
    pub fn name(self) -> &'static str {
        match self {
            Stepping::Lockstep => "lockstep",
            Stepping::Realtime => "realtime",
        }
    }
}

/// Running children, in start order.
pub struct Stack {
    children: Vec<(&'static str, Child)>,
}

/// Environment a child must not inherit (it would point it at another bus).
const FOREIGN_ENV: [&str; 8] = [
    "HANDSYNC_ZENOH_CONNECT",
    "HANDSYNC_ZENOH_LISTEN",
    "HANDSYNC_ZENOH_MODE",
    "HANDSYNC_ZENOH_CONFIG",
    "HANDSYNC_ZENOH_MULTICAST",
    "HANDSYNC_CONFIG",
    "HANDSYNC_METRICS",
    "HANDSYNC_HAND",
];

pub(super) fn spawn(
    bin: &Path,
    rendezvous: &str,
    args: &[String],
    log: &Path,
    models: Option<&Path>,
) -> Result<Child, RunError> {
    let mut cmd = Command::new(bin);
    cmd.args(["--connect", rendezvous]).args(args);
    for v in FOREIGN_ENV {
        cmd.env_remove(v);
    }
    if let Some(m) = models {
        cmd.env("HANDSYNC_MODELS_DIR", m);
    }
    let err = std::fs::File::create(log)
        .map(Stdio::from)
        .unwrap_or_else(|_| Stdio::null());
    cmd.env("RUST_LOG", "warn,handsync_sim=info")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(err)
        .kill_on_drop(true);
    cmd.spawn().map_err(|source| RunError::Spawn {
        path: bin.to_path_buf(),
        source,
    })
}

impl Stack {
    /// Starts the trial's services and waits until tactile, grasp and sim are alive, then
    /// starts the controller.
    pub async fn start(
        session: &zenoh::Session,
        keys: &Keys,
        bins: &Binaries,
        rendezvous: &str,
        spec: &TrialSpec,
        logs: &Path,
        models: &Path,
    ) -> Result<Stack, RunError> {
        let log = |s: &str| logs.join(format!("{}-{s}.log", spec.slug()));
        let mut stack = Stack { children: vec![] };
        stack.children.push((
            "tactile",
            spawn(&bins.tactile, rendezvous, &[], &log("tactile"), None)?,
        ));
        // Re-solves once per period of simulated time (the inputs' stamps): how often Eq. 17's
        // attractors are renewed per simulated second does not depend on the machine's load.
        let grasp_args = vec![
            "--clock".to_string(),
            "sim".to_string(),
            "--object-gain".to_string(),
            spec.protocol.object_gain.to_string(),
            "--delta".to_string(),
            spec.protocol.delta_s.to_string(),
        ];
        stack.children.push((
            "grasp",
            spawn(&bins.grasp, rendezvous, &grasp_args, &log("grasp"), None)?,
        ));
        stack.children.push((
            "sim",
            spawn(&bins.sim, rendezvous, &spec.sim_args(), &log("sim"), None)?,
        ));
        stack
            .wait_alive(
                session,
                keys,
                &["tactile", "grasp", "sim"],
                Duration::from_secs(60),
            )
            .await?;
        let save_gains = spec.keep_gains.is_some() && spec.controller == Controller::Adaptive;
        let ctrl_args = controller_args(spec.controller, save_gains);
        stack.children.push((
            "controller",
            spawn(
                &bins.controller,
                rendezvous,
                &ctrl_args,
                &log("controller"),
                Some(models),
            )?,
        ));
        Ok(stack)
    }

    async fn wait_alive(
        &mut self,
        session: &zenoh::Session,
        keys: &Keys,
        names: &[&str],
        limit: Duration,
    ) -> Result<(), RunError> {
        wait_for_tokens(session, keys, names, limit, || self.exited()).await
    }

    /// The first child that has exited, if any.
    pub fn exited(&mut self) -> Option<String> {
        self.children
            .iter_mut()
            .find_map(|(n, c)| c.try_wait().ok().flatten().map(|s| format!("{n} ({s})")))
    }

    /// SIGTERM to every child (last started first), SIGKILL after `grace`.
    pub async fn stop(mut self, grace: Duration) {
        stop_children(&mut self.children, grace).await;
    }
}

/// Waits (at most `limit`) until every service in `names` holds a liveliness token; fails
/// early when `exited` names a child that has exited.
pub(super) async fn wait_for_tokens(
    session: &zenoh::Session,
    keys: &Keys,
    names: &[&str],
    limit: Duration,
    mut exited: impl FnMut() -> Option<String>,
) -> Result<(), RunError> {
    let t0 = Instant::now();
    loop {
        let alive = alive_names(session, keys).await?;
        if names.iter().all(|n| alive.contains(*n)) {
            return Ok(());
        }
        if let Some(dead) = exited() {
            return Err(RunError::Lab(crate::LabError::Invalid(format!(
                "{dead} exited during start-up"
            ))));
        }
        if t0.elapsed() > limit {
            return Err(RunError::Bus(handsync_bus::BusError::Timeout(limit)));
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// The controller's flags in a lab run: no periodic status lines, 100 stale periods before
/// the safe stop (lockstep on a loaded machine), and `--save-gains` for Algorithm 1's warm
/// start.
pub(super) fn controller_args(controller: Controller, save_gains: bool) -> Vec<String> {
    let mut a: Vec<String> = [
        "--controller",
        controller.name(),
        "--status-every",
        "0",
        "--stale-periods",
        "100",
    ]
    .map(String::from)
    .to_vec();
    if save_gains {
        a.push("--save-gains".into());
    }
    a
}

/// The services whose liveliness tokens are up (asked for 300 ms).
pub async fn alive_names(
    session: &zenoh::Session,
    keys: &Keys,
) -> Result<BTreeSet<String>, handsync_bus::BusError> {
    Ok(alive_services(session, keys, Duration::from_millis(300))
        .await?
        .into_iter()
        .map(|(s, _)| s)
        .collect())
}

/// SIGTERM, then SIGKILL after `grace`.
pub async fn stop_children(children: &mut [(&'static str, Child)], grace: Duration) {
    for (_, c) in children.iter().rev() {
        handsync_bus::sigterm(c);
    }
    for (_, c) in children.iter_mut().rev() {
        if tokio::time::timeout(grace, c.wait()).await.is_err() {
            let _ = c.kill().await;
        }
    }
}

/// `handsync record` of one trial (every message of the bus into `out`).
pub fn start_recorder(bin: &Path, rendezvous: &str, out: &Path) -> Result<Child, RunError> {
    let mut cmd = Command::new(bin);
    cmd.args(["--connect", rendezvous, "record", "--out"])
        .arg(out)
        .args(["--key", "handsync/**"]);
    for v in FOREIGN_ENV {
        cmd.env_remove(v);
    }
    cmd.stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .kill_on_drop(true)
        .spawn()
        .map_err(|source| RunError::Spawn {
            path: PathBuf::from(bin),
            source,
        })
}
