//! The compose stack under test: `docker-compose` on deploy/docker-compose.yml with its own
//! project name and host port, brought down (with its volumes) when dropped, and the logs of
//! a service that broke.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Services every compose run starts (the dashboard is an opt-in profile).
pub const SERVICES: &[&str] = &[
    "sim",
    "tactile",
    "grasp",
    "controller",
    "segmenter",
    "monitor",
];

/// Why the stack cannot run here (the test is then skipped), or `None`.
pub fn unavailable() -> Option<String> {
    match Command::new("docker")
        .args(["info", "--format", "{{.ServerVersion}}"])
        .output()
    {
        Err(e) => return Some(format!("no docker client ({e})")),
        Ok(o) if !o.status.success() => {
            return Some(format!(
                "docker engine not reachable: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
        Ok(_) => {}
    }
    match Command::new("docker-compose").arg("version").output() {
        Ok(o) if o.status.success() => None,
        _ => Some("no docker-compose".into()),
    }
}

/// Images the stack needs that are not in the local engine.
pub fn missing_images(prefix: &str, tag: &str) -> Vec<String> {
    std::iter::once("zenohd")
        .chain(SERVICES.iter().copied())
        .map(|s| format!("{prefix}-{s}:{tag}"))
        .filter(|img| {
            !Command::new("docker")
                .args(["image", "inspect", img])
                .output()
                .is_ok_and(|o| o.status.success())
        })
        .collect()
}

/// Whether a compose test can run: false, after printing SKIPPED, without a Docker engine;
/// a failure naming `make_target` when the images (`HANDSYNC_IMAGE_PREFIX`,
/// `HANDSYNC_IMAGE_TAG`) are missing.
pub fn ready(what: &str, make_target: &str) -> bool {
    if let Some(why) = unavailable() {
        eprintln!("SKIPPED: {what} needs Docker: {why}");
        return false;
    }
    let prefix = std::env::var("HANDSYNC_IMAGE_PREFIX").unwrap_or_else(|_| "handsync".into());
    let tag = std::env::var("HANDSYNC_IMAGE_TAG").unwrap_or_else(|_| "local".into());
    let missing = missing_images(&prefix, &tag);
    assert!(
        missing.is_empty(),
        "images missing: {missing:?}; build them with deploy/build-images.sh ({make_target} does)"
    );
    true
}

/// One compose project.
pub struct Stack {
    project: String,
    files: Vec<PathBuf>,
    env: Vec<(String, String)>,
    port: u16,
    monitor_port: u16,
    down: bool,
}

impl Stack {
    /// A project on `deploy/docker-compose.yml` publishing the router on 127.0.0.1:`port` and
    /// the dashboard on 127.0.0.1:`monitor_port`.
    pub fn new(repo: &Path, port: u16, monitor_port: u16) -> Stack {
        Stack {
            project: format!("handsync-test-{}", std::process::id()),
            files: vec![repo.join("deploy/docker-compose.yml")],
            env: Vec::new(),
            port,
            monitor_port,
            down: false,
        }
    }

    /// The same with deploy/docker-compose.hardened.yml over it, its secrets (gen-secrets.sh)
    /// in `secrets` (a project name of its own).
    pub fn hardened(repo: &Path, port: u16, monitor_port: u16, secrets: &Path) -> Stack {
        let mut s = Stack::new(repo, port, monitor_port);
        s.project = format!("handsync-hardened-test-{}", std::process::id());
        s.files
            .push(repo.join("deploy/docker-compose.hardened.yml"));
        s.env
            .push(("HANDSYNC_SECRETS_DIR".into(), secrets.display().to_string()));
        s
    }

    /// The same under the project name `<name>-<pid>`.
    pub fn renamed(mut self, name: &str) -> Stack {
        self.project = format!("{name}-{}", std::process::id());
        self
    }

    /// The host port the router is published on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// The compose project name (its network is `<project>_default`).
    pub fn project(&self) -> &str {
        &self.project
    }

    /// The dashboard's address as seen from the host.
    pub fn monitor_addr(&self) -> String {
        format!("127.0.0.1:{}", self.monitor_port)
    }

    /// The router's endpoint as seen from the host.
    pub fn endpoint(&self) -> String {
        format!("tcp/127.0.0.1:{}", self.port)
    }

    fn command(&self, args: &[&str]) -> Command {
        let mut c = Command::new("docker-compose");
        c.arg("--no-ansi").args(["-p", &self.project]);
        for f in &self.files {
            c.arg("-f").arg(f);
        }
        c.args(args)
            .env("HANDSYNC_ROUTER_PORT", self.port.to_string())
            .env("HANDSYNC_MONITOR_PORT", self.monitor_port.to_string())
            .env("RUST_LOG", "info")
            .envs(self.env.iter().map(|(k, v)| (k, v)));
        c
    }

    /// Runs `docker-compose <args>`; Err carries its output.
    pub fn compose(&self, args: &[&str]) -> Result<Output, String> {
        let out = self
            .command(args)
            .output()
            .map_err(|e| format!("docker-compose {args:?}: {e}"))?;
        if out.status.success() {
            Ok(out)
        } else {
            Err(format!(
                "docker-compose {args:?} failed ({}):\n{}{}",
                out.status,
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            ))
        }
    }

    /// The last lines each of `services` logged (and the router's), for a failure report.
    pub fn logs(&self, services: &[&str]) -> String {
        let mut text = String::new();
        for s in services.iter().chain(std::iter::once(&"router")) {
            let o = self
                .command(&["logs", "--no-color", "--tail", "80", s])
                .output();
            text += &format!("\n===== logs of {s} =====\n");
            match o {
                Ok(o) => {
                    text += &String::from_utf8_lossy(&o.stdout);
                    text += &String::from_utf8_lossy(&o.stderr);
                }
                Err(e) => text += &format!("(docker-compose logs failed: {e})\n"),
            }
        }
        text
    }

    /// Everything `service` logged.
    pub fn full_log(&self, service: &str) -> Result<String, String> {
        let o = self.compose(&["logs", "--no-color", service])?;
        Ok(String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr))
    }

    /// Every container of the project: service → (status, exit code, restart count), from
    /// two `docker` calls (docker-compose's own are slow on a loaded machine).
    pub fn states(&self) -> Result<BTreeMap<String, (String, i64, i64)>, String> {
        let label = format!("label=com.docker.compose.project={}", self.project);
        let ids = Command::new("docker")
            .args(["ps", "-aq", "--filter", &label])
            .output()
            .map_err(|e| format!("docker ps: {e}"))?;
        let ids: Vec<String> = String::from_utf8_lossy(&ids.stdout)
            .split_whitespace()
            .map(String::from)
            .collect();
        if ids.is_empty() {
            return Err(format!("no containers of {}", self.project));
        }
        let o = Command::new("docker")
            .args([
                "inspect",
                "-f",
                "{{index .Config.Labels \"com.docker.compose.service\"}} {{.State.Status}} \
                 {{.State.ExitCode}} {{.RestartCount}}",
            ])
            .args(&ids)
            .output()
            .map_err(|e| format!("docker inspect: {e}"))?;
        let mut out = BTreeMap::new();
        for line in String::from_utf8_lossy(&o.stdout).lines() {
            let v: Vec<&str> = line.split_whitespace().collect();
            let bad = || format!("docker inspect: {line:?}");
            match v[..] {
                [svc, status, code, restarts] => {
                    let code = code.parse().map_err(|_| bad())?;
                    let restarts = restarts.parse().map_err(|_| bad())?;
                    out.insert(svc.to_string(), (status.to_string(), code, restarts));
                }
                _ => return Err(bad()),
            }
        }
        Ok(out)
    }

    /// The exit code of `service`'s (stopped) container, if docker tells.
    pub fn exit_code(&self, service: &str) -> Option<i64> {
        let id = self.compose(&["ps", "-q", service]).ok()?;
        let id = String::from_utf8_lossy(&id.stdout).trim().to_string();
        let o = Command::new("docker")
            .args(["inspect", "-f", "{{.State.ExitCode}}", &id])
            .output()
            .ok()?;
        String::from_utf8_lossy(&o.stdout).trim().parse().ok()
    }

    /// `docker-compose down -v`, once.
    pub fn down(&mut self) {
        if !self.down {
            self.down = true;
            let _ = self.command(&["down", "-v", "--timeout", "5"]).output();
        }
    }
}

impl Drop for Stack {
    fn drop(&mut self) {
        self.down();
    }
}
