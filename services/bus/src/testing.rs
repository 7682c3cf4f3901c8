//! Isolated loopback sessions for tests: explicit `tcp/127.0.0.1` endpoints on ports the OS
//! picks, multicast and gossip scouting off, every wait bounded; and [`ServiceProcess`], a
//! service binary under test on such a bus.

use crate::config::{BusConfig, BusLayer, Mode};
use crate::error::{BusError, BusResult};
use crate::keys::Keys;
use std::ffi::OsStr;
use std::future::Future;
use std::process::{ExitStatus, Stdio};
use std::time::{Duration, Instant};

pub use crate::process::{sigterm, sigterm_pid};

/// SIGTERM, then `child`'s exit status within `limit`: a service under test stops cleanly or
/// the test learns it did not.
pub async fn terminate(
    child: &mut tokio::process::Child,
    limit: Duration,
) -> BusResult<std::process::ExitStatus> {
    if !sigterm(child) {
        return Err(BusError::Process("SIGTERM could not be sent".into()));
    }
    within(limit, child.wait())
        .await?
        .map_err(|e| BusError::Process(e.to_string()))
}

/// The bound used by the helpers here.
pub const DEFAULT_WAIT: Duration = Duration::from_secs(10);

/// Runs `fut`, failing with [`BusError::Timeout`] after `limit`.
pub async fn within<T>(limit: Duration, fut: impl Future<Output = T>) -> BusResult<T> {
    tokio::time::timeout(limit, fut)
        .await
        .map_err(|_| BusError::Timeout(limit))
}

/// The zenoh configuration of an isolated loopback peer, as the services build theirs
/// ([`BusConfig`] layers) with multicast and gossip scouting off: listening on `listen`,
/// connecting to `connect`. For a session opened synchronously (`zenoh::Wait`) in a test or
/// bench process of its own.
pub fn isolated_config(listen: &[String], connect: &[String]) -> BusResult<zenoh::Config> {
    let cfg = BusConfig::from_layers(
        BusLayer::default(),
        BusLayer::default(),
        BusLayer {
            mode: Some(Mode::Peer),
            connect: Some(connect.to_vec()),
            listen: Some(listen.to_vec()),
            multicast_scouting: Some(false),
            ..Default::default()
        },
    )?;
    let mut z = cfg.to_zenoh()?;
    z.insert_json5("scouting/gossip/enabled", "false")
        .map_err(|e| BusError::Config(e.to_string()))?;
    Ok(z)
}

/// A loopback TCP port that was free a moment ago (the OS picked it).
pub fn free_port() -> BusResult<u16> {
    let l =
        std::net::TcpListener::bind("127.0.0.1:0").map_err(|e| BusError::Zenoh(e.to_string()))?;
    l.local_addr()
        .map(|a| a.port())
        .map_err(|e| BusError::Zenoh(e.to_string()))
}

/// A peer listening on a free loopback port, and the endpoint others connect to. Retries with
/// another port if the one picked was taken in between.
pub async fn listening_peer() -> BusResult<(zenoh::Session, String)> {
    let mut last = None;
    for _ in 0..5 {
        let endpoint = format!("tcp/127.0.0.1:{}", free_port()?);
        match zenoh::open(isolated_config(std::slice::from_ref(&endpoint), &[])?).await {
            Ok(s) => return Ok((s, endpoint)),
            Err(e) => last = Some(e.to_string()),
        }
    }
    Err(BusError::Zenoh(format!(
        "could not listen on a loopback port: {}",
        last.unwrap_or_default()
    )))
}

/// A peer connected to `endpoint` (and listening nowhere).
pub async fn connected_peer(endpoint: &str) -> BusResult<zenoh::Session> {
    zenoh::open(isolated_config(&[], &[endpoint.to_string()])?)
        .await
        .map_err(BusError::zenoh)
}

/// A peer connected to `endpoint` as soon as something listens there (a process still
/// starting up), retrying every 50 ms for at most `limit`.
pub async fn connected_peer_when_listening(
    endpoint: &str,
    limit: Duration,
) -> BusResult<zenoh::Session> {
    within(limit, async {
        loop {
            if let Ok(s) = connected_peer(endpoint).await {
                return s;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    })
    .await
}

/// `n` sessions in one isolated loopback mesh: the first listens, the others connect to it.
pub async fn loopback_sessions(n: usize) -> BusResult<(Vec<zenoh::Session>, String)> {
    let (first, endpoint) = listening_peer().await?;
    let mut all = vec![first];
    for _ in 1..n {
        all.push(connected_peer(&endpoint).await?);
    }
    Ok((all, endpoint))
}

/// A [`BusLayer`] (for a child process' CLI/env) that connects to `endpoint` only.
pub fn layer_connecting_to(endpoint: &str) -> BusLayer {
    BusLayer {
        mode: Some(Mode::Peer),
        connect: Some(vec![endpoint.to_string()]),
        listen: Some(vec![]),
        multicast_scouting: Some(false),
        ..Default::default()
    }
}

/// Polls `cond` every 10 ms until it holds or `limit` passes.
pub async fn wait_until(limit: Duration, mut cond: impl AsyncFnMut() -> bool) -> BusResult<()> {
    within(limit, async {
        while !cond().await {
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    })
    .await
}

/// The environment variables of the bus configuration a child must not inherit from the user
/// (a config file, a hand, endpoints, a mode).
const BUS_ENV: [&str; 6] = [
    "HANDSYNC_CONFIG",
    "HANDSYNC_HAND",
    "HANDSYNC_ZENOH_MODE",
    "HANDSYNC_ZENOH_CONNECT",
    "HANDSYNC_ZENOH_LISTEN",
    "HANDSYNC_ZENOH_CONFIG",
];

/// How long a dropped [`ServiceProcess`] gets to exit after SIGTERM before it is killed.
pub const DROP_WAIT: Duration = Duration::from_secs(5);

/// A service binary under test: spawned with the bus configuration cleared from its
/// environment (no config file, hand or endpoints from the user; multicast scouting off, so it
/// listens on a loopback port the OS picks unless told otherwise) and stdin closed; on drop it
/// gets SIGTERM and is reaped within [`DROP_WAIT`], then killed.
#[derive(Debug)]
pub struct ServiceProcess {
    child: tokio::process::Child,
}

impl ServiceProcess {
    /// `bin` as a command with the bus isolation set: add the test's own arguments
    /// (`--connect`, `--listen`, …) and environment, then [`ServiceProcess::spawn`] it.
    pub fn command(bin: impl AsRef<OsStr>) -> tokio::process::Command {
        let mut cmd = tokio::process::Command::new(bin);
        for k in BUS_ENV {
            cmd.env_remove(k);
        }
        cmd.env("HANDSYNC_ZENOH_MULTICAST", "false")
            .env("NO_COLOR", "1")
            .stdin(Stdio::null())
            .kill_on_drop(true);
        cmd
    }

    /// Starts `cmd` (made by [`ServiceProcess::command`]).
    pub fn spawn(cmd: &mut tokio::process::Command) -> BusResult<Self> {
        let program = cmd.as_std().get_program().to_string_lossy().into_owned();
        cmd.spawn()
            .map(|child| Self { child })
            .map_err(|e| BusError::Process(format!("spawn {program}: {e}")))
    }

    /// The child process (its pipes, its pid).
    pub fn child(&mut self) -> &mut tokio::process::Child {
        &mut self.child
    }

    /// The exit status, if it has exited (without waiting).
    pub fn exited(&mut self) -> BusResult<Option<ExitStatus>> {
        self.child
            .try_wait()
            .map_err(|e| BusError::Process(e.to_string()))
    }

    /// Waits until the service's liveliness token `alive/<service>/<instance>` (for `keys`'
    /// hand) is seen from `session`, at most `limit`; an error if the process exits first.
    pub async fn wait_alive(
        &mut self,
        session: &zenoh::Session,
        keys: &Keys,
        service: &str,
        instance: &str,
        limit: Duration,
    ) -> BusResult<()> {
        let key = keys.alive(service, instance)?;
        let deadline = Instant::now() + limit;
        loop {
            if let Some(status) = self.exited()? {
                return Err(BusError::Process(format!(
                    "{service}/{instance} exited ({status}) before it was alive"
                )));
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(BusError::Timeout(limit));
            }
            let replies = session
                .liveliness()
                .get(key.as_str())
                .timeout(left.min(Duration::from_millis(500)))
                .await
                .map_err(BusError::zenoh)?;
            if let Ok(Ok(reply)) = within(left, replies.recv_async()).await
                && reply.result().is_ok()
            {
                return Ok(());
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// SIGTERM, then the exit status within `limit` ([`terminate`]).
    pub async fn terminate(&mut self, limit: Duration) -> BusResult<ExitStatus> {
        terminate(&mut self.child, limit).await
    }
}

impl Drop for ServiceProcess {
    fn drop(&mut self) {
        if !matches!(self.child.try_wait(), Ok(None)) {
            return;
        }
        if sigterm(&self.child) {
            let deadline = Instant::now() + DROP_WAIT;
            while Instant::now() < deadline {
                if !matches!(self.child.try_wait(), Ok(None)) {
                    return;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        let _ = self.child.start_kill();
        let _ = self.child.try_wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_process_that_exits_is_never_alive_and_a_dropped_one_is_reaped() {
        let (session, _) = listening_peer().await.unwrap();
        let keys = Keys::new("left").unwrap();
        let mut gone = ServiceProcess::spawn(&mut ServiceProcess::command("true")).unwrap();
        let e = gone
            .wait_alive(&session, &keys, "none", "0", DEFAULT_WAIT)
            .await
            .unwrap_err();
        assert!(matches!(e, BusError::Process(_)), "{e}");

        let mut sleeper =
            ServiceProcess::spawn(ServiceProcess::command("sleep").arg("30")).unwrap();
        let pid = sleeper.child().id().unwrap() as libc::pid_t;
        let t0 = Instant::now();
        drop(sleeper);
        assert!(t0.elapsed() < DROP_WAIT, "SIGTERM ends it before the bound");
        // SAFETY: signal 0 only checks whether the (reaped) pid still exists.
        assert_ne!(unsafe { libc::kill(pid, 0) }, 0, "reaped");
    }
}
