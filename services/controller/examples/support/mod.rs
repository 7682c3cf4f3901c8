//! What the figure examples share: finding the service binaries and starting the controller
//! beside the simulated hand.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use tokio::process::{Child, Command};

/// `HANDSYNC_SIM_BIN`, else `<target>/<profile>/handsync-sim` next to this example
/// (`<target>/<profile>/examples/<name>`).
pub fn sim_binary() -> Result<PathBuf> {
    if let Some(p) = std::env::var_os("HANDSYNC_SIM_BIN") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe()?;
    let dir = exe
        .parent()
        .and_then(|p| p.parent())
        .context("target dir")?;
    let p = dir.join("handsync-sim");
    if !p.exists() {
        bail!(
            "{} not built: cargo build -p handsync-sim --bins",
            p.display()
        );
    }
    Ok(p)
}

/// handsync-controller next to the sim binary.
pub fn controller_binary(sim: &Path) -> Result<PathBuf> {
    let p = sim.with_file_name("handsync-controller");
    if !p.exists() {
        bail!(
            "{} not built: cargo build -p handsync-controller --bins",
            p.display()
        );
    }
    Ok(p)
}

/// The controller linked to the sim at `sim_endpoint`, listening on `listen`, its gains folder
/// at `models` (so a figure never reads or writes the repository's gains), no status lines,
/// stale after 100 periods, plus `extra` arguments.
pub fn spawn_controller(
    bin: &Path,
    sim_endpoint: &str,
    listen: &str,
    models: &Path,
    extra: &[&str],
) -> Result<Child> {
    Command::new(bin)
        .args(["--connect", sim_endpoint, "--listen", listen])
        .args(["--status-every", "0", "--stale-periods", "100"])
        .args(extra)
        .env("HANDSYNC_MODELS_DIR", models)
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::null())
        .kill_on_drop(true)
        .spawn()
        .context("spawn handsync-controller")
}
