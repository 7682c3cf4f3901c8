//! Where the service binaries are: `HANDSYNC_BIN_DIR`, else beside the running executable
//! (or one folder up, for a test binary in `<target>/<profile>/deps/`).

use std::path::{Path, PathBuf};

use super::error::RunError;

/// The binaries a trial starts.
#[derive(Debug, Clone)]
pub struct Binaries {
    /// `handsync-sim`, the simulated Allegro hand.
    pub sim: PathBuf,
    /// `handsync-controller`, the low-level controller.
    pub controller: PathBuf,
    /// `handsync-tactile`, the tactile service.
    pub tactile: PathBuf,
    /// `handsync-grasp`, the grasp service.
    pub grasp: PathBuf,
    /// `handsync` itself (its `record` subcommand), when present.
    pub handsync: Option<PathBuf>,
    /// `handsync-monitor` (`--monitor-http`), when present.
    pub monitor: Option<PathBuf>,
    /// `handsync-segmenter` (finger gaiting), when present.
    pub segmenter: Option<PathBuf>,
}

impl Binaries {
    /// Looks them up in `dir`.
    pub fn in_dir(dir: &Path) -> Result<Binaries, RunError> {
        let need = |name: &str| {
            let p = dir.join(name);
            if p.is_file() {
                Ok(p)
            } else {
                Err(RunError::MissingBinary {
                    name: name.into(),
                    path: p,
                })
            }
        };
        let opt = |name: &str| Some(dir.join(name)).filter(|p| p.is_file());
        Ok(Binaries {
            sim: need("handsync-sim")?,
            controller: need("handsync-controller")?,
            tactile: need("handsync-tactile")?,
            grasp: need("handsync-grasp")?,
            handsync: opt("handsync"),
            monitor: opt("handsync-monitor"),
            segmenter: opt("handsync-segmenter"),
        })
    }

    /// `HANDSYNC_BIN_DIR`, else the running executable's folder, else its parent.
    pub fn locate() -> Result<Binaries, RunError> {
        if let Some(d) = std::env::var_os("HANDSYNC_BIN_DIR") {
            return Binaries::in_dir(Path::new(&d));
        }
        let exe = std::env::current_exe().map_err(|e| RunError::Spawn {
            path: PathBuf::from("current executable"),
            source: e,
        })?;
        let here = exe.parent().unwrap_or(Path::new("."));
        match Binaries::in_dir(here) {
            Ok(b) => Ok(b),
            Err(first) => here
                .parent()
                .map(Binaries::in_dir)
                .and_then(Result::ok)
                .ok_or(first),
        }
    }
}
