//! Errors of the segmenter library.

use std::path::PathBuf;

/// Everything that can go wrong in the segmenter, from bad files to bad settings.
#[derive(Debug, thiserror::Error)]
pub enum SegmenterError {
    /// A setting is out of its valid range.
    #[error("invalid setting `{name}`: {reason}")]
    InvalidSetting {
        /// The setting's name.
        name: &'static str,
        /// Why its value is refused.
        reason: String,
    },
    /// Observation data of the wrong shape or with non-finite values.
    #[error("invalid observations: {0}")]
    InvalidObservations(String),
    /// Data too large for one sampler: samples × dim, or the memory it would allocate.
    #[error("job too large: {0}")]
    TooLarge(String),
    /// A file could not be opened or read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// A demonstration file is malformed; names the file, the line (1-based, header = line 1)
    /// and the field.
    #[error("{path}:{line}: field `{field}`: {reason}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The line, 1-based (the header is line 1).
        line: u64,
        /// The column's name.
        field: String,
        /// What is wrong with the value.
        reason: String,
    },
    /// A demonstration is structurally wrong (missing column, too short, streams do not overlap).
    #[error("{path}: {reason}")]
    Demonstration {
        /// The demonstration's file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A numerical failure (a covariance lost positive definiteness).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// The job was cancelled through its cancellation flag.
    #[error("cancelled")]
    Cancelled,
    /// JSON (de)serialisation of a plan failed.
    #[error("plan JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// Result alias of the crate.
pub type Result<T> = std::result::Result<T, SegmenterError>;

pub(crate) fn invalid(name: &'static str, reason: impl Into<String>) -> SegmenterError {
    SegmenterError::InvalidSetting {
        name,
        reason: reason.into(),
    }
}
