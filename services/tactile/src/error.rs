//! Errors of the tactile library.

use thiserror::Error;

use crate::dataset::BadRow;

#[derive(Debug, Error)]
pub enum TactileError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: CSV: {message}")]
    Csv { path: String, message: String },
    #[error(
        "{path}: header must be e1..e19 then nx,ny,nz (normal form) or \
         qf_w,qf_x,qf_y,qf_z,qc_w,qc_x,qc_y,qc_z (raw form); got {got}"
    )]
    Header { path: String, got: String },
    #[error("{path}: {} bad row(s): {}", rows.len(), summarize(rows))]
    BadRows { path: String, rows: Vec<BadRow> },
    #[error("dataset is empty or too small: {0}")]
    TooSmall(String),
    #[error("invalid input: {0}")]
    Invalid(String),
    #[error("libtorch: {0}")]
    Torch(#[from] tch::TchError),
    #[error("{path}: plot: {why}")]
    Plot { path: String, why: String },
    #[error("model metadata {path}: {message}")]
    Metadata { path: String, message: String },
}

fn summarize(rows: &[BadRow]) -> String {
    const SHOWN: usize = 10;
    let mut parts: Vec<String> = rows.iter().take(SHOWN).map(|r| r.to_string()).collect();
    if rows.len() > SHOWN {
        parts.push(format!("... and {} more", rows.len() - SHOWN));
    }
    parts.join("; ")
}
