//! The Passive-DS baseline (the paper's ref. [51]: Kronander & Billard, "Passive Interaction
//! Control With Dynamical Systems", IEEE RA-L 1(1), 2016).

use nalgebra::Matrix3;

use crate::error::{ControllerError, ensure_positive};
use crate::types::TaskVector;

/// Below this ‖f(x)‖ (m/s) the damping basis keeps its last first axis.
pub const MIN_DIRECTION_SPEED: f64 = 1e-9;

/// Gains Λ = diag(λ₁, λ₂, λ₃) of D(x) = Q(x) Λ Q(x)ᵀ, N·s/m.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PassiveDsParams {
    /// λ₁: damping along the desired velocity f(x).
    pub lambda1: f64,
    /// λ₂, λ₃: damping across it.
    pub lambda_perp: [f64; 2],
}

impl Default for PassiveDsParams {
    fn default() -> Self {
        Self {
            lambda1: 20.0,
            lambda_perp: [10.0, 10.0],
        }
    }
}

impl PassiveDsParams {
    /// All three gains positive and finite.
    pub fn validate(&self) -> Result<(), ControllerError> {
        ensure_positive(self.lambda1, "lambda1")?;
        ensure_positive(self.lambda_perp[0], "lambda2")?;
        ensure_positive(self.lambda_perp[1], "lambda3")
    }
}

/// The orthonormal basis Q = [e₁ e₂ e₃] with e₁ = f/‖f‖ (or `previous_axis` when f ≈ 0) and
/// e₂, e₃ a fixed-rule completion (Gram–Schmidt on the coordinate axis least aligned with e₁,
/// then e₃ = e₁ × e₂). Returns Q (right-handed, det = +1).
pub fn damping_basis(f: &TaskVector, previous_axis: &TaskVector) -> Matrix3<f64> {
    let n = f.norm();
    let e1 = if n > MIN_DIRECTION_SPEED {
        f / n
    } else {
        *previous_axis
    };
    let a = e1.iamin();
    let mut seed = TaskVector::zeros();
    seed[a] = 1.0;
    let e2 = (seed - e1 * e1.dot(&seed)).normalize();
    let e3 = e1.cross(&e2);
    Matrix3::from_columns(&[e1, e2, e3])
}

/// Passive-DS task-space law u = −D(x)(ẋ − f(x)), D = Q Λ Qᵀ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassiveDs {
    params: PassiveDsParams,
    axis: TaskVector,
}

impl PassiveDs {
    /// A law with these gains.
    pub fn new(params: PassiveDsParams) -> Result<Self, ControllerError> {
        params.validate()?;
        Ok(Self {
            params,
            axis: TaskVector::x(),
        })
    }

    /// The gains.
    pub fn params(&self) -> &PassiveDsParams {
        &self.params
    }

    /// D(x) for desired velocity f; remembers e₁ for the next call.
    pub fn damping_matrix(&mut self, f: &TaskVector) -> Matrix3<f64> {
        let q = damping_basis(f, &self.axis);
        self.axis = q.column(0).into_owned();
        let l = Matrix3::from_diagonal(&TaskVector::new(
            self.params.lambda1,
            self.params.lambda_perp[0],
            self.params.lambda_perp[1],
        ));
        q * l * q.transpose()
    }

    /// u = −D(x)(ẋ − f(x)), N.
    pub fn force(&mut self, x_dot: &TaskVector, f: &TaskVector) -> TaskVector {
        let d = self.damping_matrix(f);
        -(d * (x_dot - f))
    }
}
