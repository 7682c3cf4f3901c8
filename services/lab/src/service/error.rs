//! Errors of the runner.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Lab(#[from] crate::LabError),
    #[error("bus: {0}")]
    Bus(#[from] handsync_bus::BusError),
    #[error(
        "{name} is not built (no {path}); build the services with cargo build --release --workspace --bins, or set HANDSYNC_BIN_DIR"
    )]
    MissingBinary { name: String, path: PathBuf },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("starting {path}: {source}")]
    Spawn {
        path: PathBuf,
        source: std::io::Error,
    },
}
