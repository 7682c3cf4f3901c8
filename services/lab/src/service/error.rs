//! Errors of the runner.

use std::path::PathBuf;

/// Why a run (or one trial of it) failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// An error of the lab crate itself.
    #[error(transparent)]
    Lab(#[from] crate::LabError),
    /// The runner's bus node failed.
    #[error("bus: {0}")]
    Bus(#[from] handsync_bus::BusError),
    #[error(
        "{name} is not built (no {path}); build the services with cargo build --release --workspace --bins, or set HANDSYNC_BIN_DIR"
    )]
    /// A service binary the run needs is not built.
    MissingBinary {
        /// The binary's name.
        name: String,
        /// Where it was looked for.
        path: PathBuf,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Starting a service binary failed.
    #[error("starting {path}: {source}")]
    Spawn {
        /// The binary.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}
