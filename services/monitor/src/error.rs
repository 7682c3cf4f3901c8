//! Errors of the monitor library.

/// What can go wrong turning operator input into a bus command, or serving.
#[derive(Debug, thiserror::Error)]
pub enum MonitorError {
    /// A command body is malformed or out of range.
    #[error("invalid command: {0}")]
    InvalidCommand(String),
    /// The operator token configuration is unusable.
    #[error("operator token: {0}")]
    Token(String),
}

/// Result alias of the monitor library.
pub type MonitorResult<T> = Result<T, MonitorError>;
