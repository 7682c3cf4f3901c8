//! Why a handsync message could not be turned into a Foxglove one.

/// A handsync message the mapping refuses: the caller counts it and drops it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    /// A number that must be finite is NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// The field, e.g. `fingers[2].position`.
        what: String,
    },
    /// A field the mapping needs is absent.
    #[error("{what} is missing")]
    Missing {
        /// The field, e.g. `position`.
        what: String,
    },
    /// A finger value outside index, middle, ring, thumb.
    #[error("{what}: {value} is not a finger (index, middle, ring or thumb)")]
    UnknownFinger {
        /// The field, e.g. `fingers[0].finger`.
        what: String,
        /// The wire value.
        value: i32,
    },
    /// A direction that must have a length (a contact normal, a quaternion) is zero.
    #[error("{what} has no direction (zero length)")]
    Degenerate {
        /// The field, e.g. `normal`.
        what: String,
    },
}

/// The result of a mapping.
pub type MapResult<T> = Result<T, MapError>;
