//! Errors of the bus layer.

/// Everything that can go wrong opening sessions, declaring entities or handling payloads.
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// zenoh refused an operation (open, declare, put, query).
    #[error("zenoh: {0}")]
    Zenoh(String),
    /// The layered configuration (file → env → CLI) is inconsistent or unreadable.
    #[error("configuration: {0}")]
    Config(String),
    /// A key expression part (hand, service, instance, job id) is not a single plain chunk.
    #[error("invalid key part {part:?}: {why}")]
    InvalidKeyPart {
        /// The part as given.
        part: String,
        /// What is wrong with it.
        why: &'static str,
    },
    /// A payload could not be decoded as the expected protobuf message.
    #[error("decode {type_name}: {source}")]
    Decode {
        /// The expected message's protobuf type name.
        type_name: &'static str,
        /// prost's reason.
        #[source]
        source: prost::DecodeError,
    },
    /// A payload decoded but its content breaks the message's contract.
    #[error("invalid {type_name}: {why}")]
    Invalid {
        /// The message's protobuf type name.
        type_name: &'static str,
        /// The broken rule, from [`BusMessage::validate`](crate::BusMessage::validate).
        why: String,
    },
    /// A bounded wait ran out.
    #[error("timed out after {0:?}")]
    Timeout(std::time::Duration),
    /// A child process (a service under test) could not be signalled or waited for.
    #[error("process: {0}")]
    Process(String),
}

impl BusError {
    #[cfg(feature = "session")]
    pub(crate) fn zenoh(e: impl std::fmt::Display) -> Self {
        BusError::Zenoh(e.to_string())
    }
}

/// Result alias of the bus layer.
pub type BusResult<T> = Result<T, BusError>;
