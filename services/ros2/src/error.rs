//! Why a payload could not be decoded, or a message could not be mapped.

/// A CDR payload that does not decode as the expected type.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CdrError {
    /// The payload ends before a field.
    #[error("truncated: {what} at body offset {at}")]
    Truncated {
        /// The field being read.
        what: &'static str,
        /// Offset in the body (after the encapsulation header).
        at: usize,
    },
    /// The encapsulation header is not plain CDR (`00 00` or `00 01`).
    #[error("encapsulation {:02x} {:02x} is not plain CDR (00 01 little-endian, 00 00 big-endian)", .0[0], .0[1])]
    Encapsulation([u8; 2]),
    /// A sequence or string length larger than the payload (or than [`crate::cdr::MAX_SEQUENCE`]).
    #[error("{what}: length {len} at body offset {at} does not fit the payload")]
    BadLength {
        /// The field being read.
        what: &'static str,
        /// The length the payload claims.
        len: usize,
        /// Offset in the body.
        at: usize,
    },
    /// A string without its terminating NUL.
    #[error("{what}: string at body offset {at} is not NUL-terminated")]
    NotTerminated {
        /// The field being read.
        what: &'static str,
        /// Offset in the body.
        at: usize,
    },
    /// A string that is not UTF-8.
    #[error("{what}: string at body offset {at} is not UTF-8")]
    NotUtf8 {
        /// The field being read.
        what: &'static str,
        /// Offset in the body.
        at: usize,
    },
    /// Bytes left after the message (another type on the topic, most likely).
    #[error("{what}: {extra} bytes left after the message")]
    Trailing {
        /// The message type.
        what: &'static str,
        /// Bytes left.
        extra: usize,
    },
}

/// A ROS message (or a handsync one) that the joint mapping refuses: counted and dropped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    /// The payload is not the CDR type expected.
    #[error("not a {ty}: {source}")]
    Cdr {
        /// The ROS type expected.
        ty: &'static str,
        /// What went wrong.
        source: CdrError,
    },
    /// A joint name that is not one of the hand's 16 (with the configured prefix).
    #[error("unknown joint name {name:?} (expected {prefix}joint00 … {prefix}joint33)")]
    UnknownJoint {
        /// The name received.
        name: String,
        /// The configured prefix.
        prefix: String,
    },
    /// The same joint twice in one message.
    #[error("joint {0:?} appears twice")]
    DuplicateJoint(String),
    /// A joint of the hand the message does not name.
    #[error("joint {0:?} is missing")]
    MissingJoint(String),
    /// An array of the wrong length.
    #[error("{what}: {got} values, expected {expected}")]
    WrongSize {
        /// The field.
        what: &'static str,
        /// Values received.
        got: usize,
        /// Values expected.
        expected: usize,
    },
    /// A NaN or infinite value.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// The field.
        what: &'static str,
        /// Its index in the message as received.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A field the mapping needs is absent.
    #[error("{0} is missing")]
    Missing(&'static str),
    /// A finger value outside index, middle, ring, thumb.
    #[error("finger {0} is not index, middle, ring or thumb")]
    UnknownFinger(i32),
    /// A configuration value (a joint prefix, a topic name) that cannot be used.
    #[error("{0}")]
    Config(String),
}
