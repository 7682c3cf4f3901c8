//! Errors of the library core.

use std::path::PathBuf;

/// What can go wrong outside a trial (a trial's own failures are verdicts, not errors).
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    /// A name that is no experiment, object, task or controller.
    #[error("unknown {what} {name:?} (expected one of: {expected})")]
    Unknown {
        what: &'static str,
        name: String,
        expected: String,
    },
    /// An option out of its range.
    #[error("{0}")]
    Invalid(String),
    /// Writing an output file.
    #[error("writing {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Drawing a figure.
    #[error("plotting {path}: {why}")]
    Plot { path: PathBuf, why: String },
}

impl LabError {
    pub(crate) fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> LabError + '_ {
        move |source| LabError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
