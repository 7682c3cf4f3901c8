//! Errors of the library core.

use std::path::PathBuf;

/// What can go wrong outside a trial (a trial's own failures are verdicts, not errors).
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    /// A name that is no experiment, object, task or controller.
    #[error("unknown {what} {name:?} (expected one of: {expected})")]
    Unknown {
        /// Which kind of name (experiment, object, task, controller).
        what: &'static str,
        /// The name given.
        name: String,
        /// The names it could be, comma-separated.
        expected: String,
    },
    /// An option out of its range.
    #[error("{0}")]
    Invalid(String),
    /// Writing an output file.
    #[error("writing {path}: {source}")]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Drawing a figure.
    #[error("plotting {path}: {why}")]
    Plot {
        /// The figure's file.
        path: PathBuf,
        /// What the plotting library reported.
        why: String,
    },
}

impl LabError {
    pub(crate) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> LabError + '_ {
        move |source| LabError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
