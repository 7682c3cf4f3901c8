//! Errors of the hand model.

use thiserror::Error;

/// Why a hand model could not be built or queried.
#[derive(Debug, Error)]
pub enum HandError {
    #[error("MJCF is not well-formed XML: {0}")]
    Xml(#[from] roxmltree::Error),
    #[error("cannot read MJCF file {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("MJCF has no <{0}> element")]
    Missing(String),
    #[error("MJCF body `{0}` not found")]
    BodyNotFound(String),
    #[error("MJCF attribute `{attr}` of `{element}` is invalid: {reason}")]
    BadAttribute {
        element: String,
        attr: String,
        reason: String,
    },
    #[error("MJCF element `{element}` uses `{attr}`, which this parser does not support")]
    Unsupported { element: String, attr: String },
    #[error("finger chain `{finger}` has {found} hinge joints, expected 4")]
    JointCount { finger: String, found: usize },
    #[error("no motor drives joint `{0}`")]
    NoMotor(String),
}
