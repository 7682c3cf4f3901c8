//! Errors of the controller library. Variants carry only `'static` data so that the per-cycle
//! path can return them without allocating.

/// Everything the controller can refuse or fail at.
#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    /// A value from outside (joint state, time step, parameter, file) was NaN or infinite.
    #[error("non-finite value in {0}")]
    NonFinite(&'static str),
    /// A parameter is outside its admissible range.
    #[error("invalid parameter `{name}`: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// An input had the wrong number of values.
    #[error("{what}: expected {expected} values, got {got}")]
    WrongSize {
        /// What was being read.
        what: &'static str,
        /// How many values were expected.
        expected: usize,
        /// How many arrived.
        got: usize,
    },
    /// The Lyapunov equation of the reference model could not be solved with P ≻ 0.
    #[error("Lyapunov equation P A_r + A_rᵀ P = −Q: {0}")]
    Lyapunov(&'static str),
    /// The clarabel QP could not be set up.
    #[error("QP setup (Eq. 23): {0}")]
    QpSetup(String),
    /// A lifecycle call came in the wrong order (e.g. `step` before `start`).
    #[error("lifecycle: {0}")]
    Lifecycle(&'static str),
    /// Reading or writing a gains file failed.
    #[error("gains file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A gains file did not parse.
    #[error("gains file does not parse: {0}")]
    Parse(#[from] serde_json::Error),
}

/// Rejects NaN and infinities in a slice of inputs.
pub(crate) fn ensure_finite(values: &[f64], what: &'static str) -> Result<(), ControllerError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ControllerError::NonFinite(what))
    }
}

/// Rejects a parameter that is not finite and strictly positive.
pub(crate) fn ensure_positive(value: f64, name: &'static str) -> Result<(), ControllerError> {
    if !value.is_finite() {
        return Err(ControllerError::NonFinite(name));
    }
    if value <= 0.0 {
        return Err(ControllerError::InvalidParameter {
            name,
            reason: "must be > 0",
        });
    }
    Ok(())
}
