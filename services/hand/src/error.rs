//! Errors of the hand model.

use thiserror::Error;

/// Why a hand model could not be built or queried.
#[derive(Debug, Error)]
pub enum HandError {
    /// The MJCF is not well-formed XML.
    #[error("MJCF is not well-formed XML: {0}")]
    Xml(#[from] roxmltree::Error),
    /// The MJCF file could not be read.
    #[error("cannot read MJCF file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// A required element is absent.
    #[error("MJCF has no <{0}> element")]
    Missing(String),
    /// A body the model needs is absent.
    #[error("MJCF body `{0}` not found")]
    BodyNotFound(String),
    /// An attribute's value cannot be read.
    #[error("MJCF attribute `{attr}` of `{element}` is invalid: {reason}")]
    BadAttribute {
        /// The element.
        element: String,
        /// The attribute.
        attr: String,
        /// What is wrong with its value.
        reason: String,
    },
    /// An attribute this parser does not support.
    #[error("MJCF element `{element}` uses `{attr}`, which this parser does not support")]
    Unsupported {
        /// The element.
        element: String,
        /// The attribute.
        attr: String,
    },
    /// A finger's chain does not have 4 hinge joints.
    #[error("finger chain `{finger}` has {found} hinge joints, expected 4")]
    JointCount {
        /// The finger's name prefix.
        finger: String,
        /// Hinges found.
        found: usize,
    },
    /// A joint has no actuator.
    #[error("no motor drives joint `{0}`")]
    NoMotor(String),
}
