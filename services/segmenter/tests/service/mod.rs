//! Spawning real `handsync-segmenter` processes on an isolated loopback mesh.

#![allow(dead_code)]

use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

use handsync_bus::testing::{ServiceProcess, free_port};
use tokio::io::{AsyncBufReadExt, BufReader, Lines};
use tokio::process::{Child, ChildStdout, Command};

pub const BIN: &str = env!("CARGO_BIN_EXE_handsync-segmenter");
/// Bound on every wait in these tests.
pub const WAIT: Duration = Duration::from_secs(30);

/// A free loopback endpoint.
pub fn endpoint() -> String {
    format!("tcp/127.0.0.1:{}", free_port().expect("free port"))
}

/// The bus environment of a child: loopback only, no multicast, nothing from the user's env.
pub fn bus_env(cmd: &mut Command) -> &mut Command {
    cmd.env("HANDSYNC_ZENOH_LISTEN", "")
        .env("HANDSYNC_ZENOH_CONNECT", "")
        .env("HANDSYNC_ZENOH_MULTICAST", "false")
        .env_remove("HANDSYNC_CONFIG")
        .env_remove("HANDSYNC_ZENOH_CONFIG")
        .env("RUST_LOG", "info,zenoh=warn")
        .kill_on_drop(true)
}

/// A worker listening on `listen` and connected to `connect`.
pub fn worker(instance: &str, listen: &str, connect: &[&str], plans: &Path) -> ServiceProcess {
    let mut cmd = ServiceProcess::command(BIN);
    cmd.env("RUST_LOG", "info,zenoh=warn")
        .args(["serve", "--instance", instance, "--threads", "1"])
        .args(["--slots-per-worker", "1", "--listen", listen])
        .arg("--plans-dir")
        .arg(plans);
    for c in connect {
        cmd.args(["--connect", c]);
    }
    cmd.stdout(Stdio::null()).stderr(Stdio::inherit());
    ServiceProcess::spawn(&mut cmd).expect("spawn worker")
}

/// The small synthetic job's arguments (2 short demonstrations, few sweeps: debug-build sized).
pub fn job_args(trials: u32, iterations: u32, seed: u64) -> Vec<String> {
    ["--demo", "synthetic", "--demos", "2", "--cycles", "1"]
        .iter()
        .map(|s| s.to_string())
        .chain([
            "--trials".into(),
            trials.to_string(),
            "--iterations".into(),
            iterations.to_string(),
            "--seed".into(),
            seed.to_string(),
        ])
        .collect()
}

/// `submit` connected to `connect`, stdout piped line by line.
pub fn submit(connect: &[&str], extra: &[String]) -> (Child, Lines<BufReader<ChildStdout>>) {
    let mut cmd = Command::new(BIN);
    bus_env(&mut cmd).arg("submit").args(extra);
    for c in connect {
        cmd.args(["--connect", c]);
    }
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("spawn submit");
    let out = child.stdout.take().expect("stdout");
    (child, BufReader::new(out).lines())
}

/// Reads lines until one contains `needle` (bounded), returning every line read.
pub async fn read_until(lines: &mut Lines<BufReader<ChildStdout>>, needle: &str) -> Vec<String> {
    read_until_line(lines, needle, |l| l.contains(needle)).await
}

/// Reads lines until one satisfies `hit` (bounded; `what` names it in the failure), returning
/// every line read.
pub async fn read_until_line(
    lines: &mut Lines<BufReader<ChildStdout>>,
    what: &str,
    hit: impl Fn(&str) -> bool,
) -> Vec<String> {
    let mut seen = Vec::new();
    let found = tokio::time::timeout(WAIT, async {
        while let Ok(Some(l)) = lines.next_line().await {
            let done = hit(&l);
            seen.push(l);
            if done {
                return true;
            }
        }
        false
    })
    .await;
    assert!(
        matches!(found, Ok(true)),
        "no line with {what}; output so far: {seen:#?}"
    );
    seen
}

/// Waits (bounded) for a child to exit, returning whether it succeeded.
pub async fn exit_ok(child: &mut Child) -> bool {
    tokio::time::timeout(WAIT, child.wait())
        .await
        .expect("child did not exit in time")
        .expect("wait")
        .success()
}

/// Waits (bounded) until `path` exists.
pub async fn wait_file(path: &Path) {
    handsync_bus::testing::wait_until(WAIT, async || path.exists())
        .await
        .unwrap_or_else(|_| panic!("{} never appeared", path.display()));
}
