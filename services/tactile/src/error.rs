//! Errors of the tactile library.

use thiserror::Error;

use crate::dataset::BadRow;

/// Why a data set, a model or an estimate could not be had.
#[derive(Debug, Error)]
pub enum TactileError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// A CSV file is malformed.
    #[error("{path}: CSV: {message}")]
    Csv {
        /// The file.
        path: String,
        /// The CSV reader's reason.
        message: String,
    },
    /// A CSV's header is neither form.
    #[error(
        "{path}: header must be e1..e19 then nx,ny,nz (normal form) or \
         qf_w,qf_x,qf_y,qf_z,qc_w,qc_x,qc_y,qc_z (raw form); got {got}"
    )]
    Header {
        /// The file.
        path: String,
        /// The header found.
        got: String,
    },
    /// Rows that could not be used (and were not to be skipped).
    #[error("{path}: {} bad row(s): {}", rows.len(), summarize(rows))]
    BadRows {
        /// The file.
        path: String,
        /// The rows and why.
        rows: Vec<BadRow>,
    },
    /// Too few samples for what was asked.
    #[error("dataset is empty or too small: {0}")]
    TooSmall(String),
    /// An argument or a value out of range.
    #[error("invalid input: {0}")]
    Invalid(String),
    /// libtorch failed.
    #[error("libtorch: {0}")]
    Torch(#[from] tch::TchError),
    /// A plot could not be drawn.
    #[error("{path}: plot: {why}")]
    Plot {
        /// The image file.
        path: String,
        /// The plotting library's reason.
        why: String,
    },
    /// A model's metadata file is unusable.
    #[error("model metadata {path}: {message}")]
    Metadata {
        /// The metadata file.
        path: String,
        /// What is wrong with it.
        message: String,
    },
}

fn summarize(rows: &[BadRow]) -> String {
    const SHOWN: usize = 10;
    let mut parts: Vec<String> = rows.iter().take(SHOWN).map(|r| r.to_string()).collect();
    if rows.len() > SHOWN {
        parts.push(format!("... and {} more", rows.len() - SHOWN));
    }
    parts.join("; ")
}
