//! Errors raised at the library boundary: every malformed grasp problem is rejected here,
//! before any matrix is built or any solver is started.

use thiserror::Error;

/// Everything that can be wrong with a grasp problem handed to this crate.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GraspError {
    /// A number that must be finite is NaN or infinite.
    #[error("{what} is not finite (NaN or infinite)")]
    NonFinite {
        /// Which input, e.g. "contact 2 position".
        what: String,
    },
    /// A contact normal (or other direction) has (near) zero length.
    #[error("{what} has zero length; a direction is required")]
    ZeroVector {
        /// Which input.
        what: String,
    },
    /// A contact-frame axis is not unit length.
    #[error("contact frame axis {axis} has norm {norm}, expected 1")]
    NotUnit {
        /// "n", "t" or "o".
        axis: &'static str,
        /// The offending norm.
        norm: f64,
    },
    /// Contact-frame axes are not mutually orthogonal.
    #[error("contact frame axes {a} and {b} are not orthogonal (dot product {dot})")]
    NotOrthogonal {
        /// First axis.
        a: &'static str,
        /// Second axis.
        b: &'static str,
        /// Their dot product.
        dot: f64,
    },
    /// {n̂, t̂, ô} is left-handed (n̂ × t̂ = −ô).
    #[error("contact frame is left-handed: n × t must equal o")]
    LeftHanded,
    /// The LP needs at least two contacts.
    #[error("at least 2 contacts are needed for a grasp, got {got}")]
    TooFewContacts {
        /// Number supplied.
        got: usize,
    },
    /// More contacts than the crate supports.
    #[error("at most {max} contacts are supported, got {got}")]
    TooManyContacts {
        /// Number supplied.
        got: usize,
        /// Supported maximum.
        max: usize,
    },
    /// Two contacts lie (almost) on the same point.
    #[error("contacts {a} and {b} coincide (distance {distance:e} < {min_separation:e})")]
    CoincidentContacts {
        /// First contact index.
        a: usize,
        /// Second contact index.
        b: usize,
        /// Their distance.
        distance: f64,
        /// The separation below which contacts count as coincident.
        min_separation: f64,
    },
    /// A contact normal does not point toward the object (checked against its centre of mass).
    #[error(
        "contact {contact}: normal points away from the object's centre of mass \
         (n·(com − p) = {dot:e} ≤ 0); normals must point into the object"
    )]
    NormalAwayFromObject {
        /// Contact index.
        contact: usize,
        /// n̂·(com − p).
        dot: f64,
    },
    /// μ = μ_n − tan(ε_nm) ≤ 0: the friction model has no cone left.
    #[error(
        "effective friction mu = mu_n - tan(eps_nm) = {effective} <= 0 \
         (mu_n = {nominal}, eps_nm = {normal_error} rad): no friction cone to optimise over"
    )]
    NonPositiveFriction {
        /// μ_n.
        nominal: f64,
        /// ε_nm in radians.
        normal_error: f64,
        /// μ_n − tan(ε_nm).
        effective: f64,
    },
    /// ε_nm outside [0, π/2).
    #[error("contact-normal error eps_nm = {0} rad must lie in [0, pi/2)")]
    InvalidNormalError(f64),
    /// Unsupported number of pyramid facets.
    #[error("friction pyramid needs between {min} and {max} facets, got {got}")]
    InvalidFacetCount {
        /// Requested facets.
        got: usize,
        /// Minimum.
        min: usize,
        /// Maximum.
        max: usize,
    },
    /// The plane of motion cannot be derived from the contacts.
    #[error(
        "plane of motion undetermined: the contacts are collinear; \
         give the plane normal explicitly"
    )]
    PlaneUndetermined,
    /// A planar problem whose contact normal leaves the plane of motion.
    #[error(
        "contact {contact}'s normal is {degrees:.1}° out of the plane of motion (planar model: at most {max_degrees:.0}°); use the spatial model"
    )]
    NormalOutOfPlane {
        /// The contact's index.
        contact: usize,
        /// Its normal's angle out of the plane (degrees).
        degrees: f64,
        /// The largest the planar model accepts (degrees).
        max_degrees: f64,
    },
    /// K_x is not symmetric positive definite.
    #[error("stiffness K_x must be symmetric positive definite")]
    StiffnessNotPositiveDefinite,
    /// A tolerance or separation parameter is not finite and positive.
    #[error("{what} must be finite and > 0, got {value}")]
    NotPositive {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// A contact index is out of range.
    #[error("contact index {index} out of range ({count} contacts)")]
    ContactIndexOutOfRange {
        /// Index asked for.
        index: usize,
        /// Number of contacts.
        count: usize,
    },
    /// clarabel refused to set up the problem (should not happen for validated input).
    #[error("clarabel rejected the LP: {0}")]
    SolverSetup(String),
}

/// Reject NaN/inf in a slice of numbers.
pub(crate) fn check_finite(
    values: &[f64],
    what: impl FnOnce() -> String,
) -> Result<(), GraspError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(GraspError::NonFinite { what: what() })
    }
}

/// Reject a tolerance that is not finite and strictly positive.
pub(crate) fn check_positive(value: f64, what: &'static str) -> Result<f64, GraspError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(GraspError::NotPositive { what, value })
    }
}
