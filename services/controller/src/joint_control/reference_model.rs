//! Section V-B: the nominal (reference) joint-space dynamics of one finger.

use nalgebra::{SMatrix, SVector};

use crate::error::{ControllerError, ensure_finite, ensure_positive};
use crate::joint_control::lyapunov::solve_lyapunov;
use crate::types::{JOINTS_PER_FINGER as NJ, JointState, JointVector, STATE_DIM as NS};

/// A_r (2n_j × 2n_j).
pub type StateMatrix = SMatrix<f64, NS, NS>;
/// B_r (2n_j × n_j).
pub type InputMatrix = SMatrix<f64, NS, NJ>;

/// Parameters of the default reference model: one critically damped (by default)
/// second-order system per joint.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferenceModelParams {
    /// Natural frequency ωⱼ of joint j's reference, rad/s.
    pub natural_frequency: [f64; NJ],
    /// Damping ratio of joint j's reference.
    pub damping_ratio: [f64; NJ],
    /// Diagonal of Q ≻ 0 in P A_r + A_rᵀ P = −Q (first n_j for q, last n_j for q̇).
    pub q_diagonal: [f64; NS],
}

impl Default for ReferenceModelParams {
    fn default() -> Self {
        Self {
            natural_frequency: [20.0; NJ],
            damping_ratio: [1.0; NJ],
            q_diagonal: [1.0; NS],
        }
    }
}

/// Eq. 11: ζ̇_r = A_r ζ_r + B_r r, with ζ = [qᵀ, q̇ᵀ]ᵀ.
///
/// The paper asks for "A_r ≻ 0" but also for P A_r + A_rᵀ P = −Q with P, Q ≻ 0 (Theorem 4),
/// which holds only for a Hurwitz A_r; we read "≻ 0" as "stable". The default is, per joint j,
///
/// ```text
/// A_r = [ 0      I    ]     B_r = [ 0 ]      K = diag(ωⱼ²), D = diag(2 ζⱼ ωⱼ)
///       [ −K    −D    ]           [ K ]
/// ```
///
/// i.e. q̈_r = K (r − q_r) − D q̇_r: the first block row is the kinematic identity d(q)/dt = q̇,
/// the second a spring-damper pulling q_r to r; eigenvalues −ζω ± ω√(ζ²−1) (−ω double for
/// ζ = 1), so A_r is Hurwitz and rank(B_r) = n_j. Appendix B-A's regulation signal then reads
/// r = −B_r† A_r ζ^d = q^d + K⁻¹ D q̇^d, so q̈_r = K (q^d − q_r) + D (q̇^d − q̇_r): the reference
/// is a PD tracker of ζ^d with the same time constant on every joint.
#[derive(Debug, Clone, Copy, PartialEq)]
#[doc(alias = "Eq. 11")]
pub struct ReferenceModel {
    a_r: StateMatrix,
    b_r: InputMatrix,
    b_r_pinv: SMatrix<f64, NJ, NS>,
    /// −B_r† A_r, the map ζ^d ↦ r of Appendix B-A.
    regulation_map: SMatrix<f64, NJ, NS>,
    q: StateMatrix,
    p: StateMatrix,
    /// B_rᵀ P, used by Eq. 14 every cycle.
    b_r_t_p: SMatrix<f64, NJ, NS>,
}

impl Default for ReferenceModel {
    fn default() -> Self {
        Self::second_order(&ReferenceModelParams::default())
            .expect("the default reference model is Hurwitz")
    }
}

impl ReferenceModel {
    /// The default per-joint second-order model (see the type's documentation).
    pub fn second_order(params: &ReferenceModelParams) -> Result<Self, ControllerError> {
        let mut a_r = StateMatrix::zeros();
        let mut b_r = InputMatrix::zeros();
        for j in 0..NJ {
            let w = params.natural_frequency[j];
            let zeta = params.damping_ratio[j];
            ensure_positive(w, "natural_frequency")?;
            ensure_positive(zeta, "damping_ratio")?;
            a_r[(j, NJ + j)] = 1.0;
            a_r[(NJ + j, j)] = -w * w;
            a_r[(NJ + j, NJ + j)] = -2.0 * zeta * w;
            b_r[(NJ + j, j)] = w * w;
        }
        for &v in &params.q_diagonal {
            ensure_positive(v, "q_diagonal")?;
        }
        let q =
            StateMatrix::from_diagonal(&SVector::<f64, NS>::from_column_slice(&params.q_diagonal));
        Self::from_matrices(a_r, b_r, q)
    }

    /// Any Hurwitz A_r with rank(B_r) = n_j and Q ≻ 0; P solves P A_r + A_rᵀ P = −Q.
    pub fn from_matrices(
        a_r: StateMatrix,
        b_r: InputMatrix,
        q: StateMatrix,
    ) -> Result<Self, ControllerError> {
        ensure_finite(a_r.as_slice(), "A_r")?;
        ensure_finite(b_r.as_slice(), "B_r")?;
        let svd = b_r.svd(false, false);
        let smax = svd.singular_values.max();
        if svd.singular_values.min() <= 1e-9 * smax.max(1e-300) {
            return Err(ControllerError::InvalidParameter {
                name: "B_r",
                reason: "rank(B_r) must be n_j",
            });
        }
        let p = solve_lyapunov(&a_r, &q)?;
        let b_r_pinv =
            (b_r.transpose() * b_r)
                .try_inverse()
                .ok_or(ControllerError::InvalidParameter {
                    name: "B_r",
                    reason: "B_rᵀ B_r is singular",
                })?
                * b_r.transpose();
        let regulation_map = -(b_r_pinv * a_r);
        let b_r_t_p = b_r.transpose() * p;
        Ok(Self {
            a_r,
            b_r,
            b_r_pinv,
            regulation_map,
            q,
            p,
            b_r_t_p,
        })
    }

    /// A_r.
    pub fn a_r(&self) -> &StateMatrix {
        &self.a_r
    }
    /// B_r.
    pub fn b_r(&self) -> &InputMatrix {
        &self.b_r
    }
    /// B_r† = (B_rᵀ B_r)⁻¹ B_rᵀ.
    pub fn b_r_pinv(&self) -> &SMatrix<f64, NJ, NS> {
        &self.b_r_pinv
    }
    /// Q.
    pub fn q(&self) -> &StateMatrix {
        &self.q
    }
    /// P ≻ 0 with P A_r + A_rᵀ P = −Q.
    pub fn p(&self) -> &StateMatrix {
        &self.p
    }
    /// B_rᵀ P.
    pub fn b_r_t_p(&self) -> &SMatrix<f64, NJ, NS> {
        &self.b_r_t_p
    }
    /// −B_r† A_r.
    pub fn regulation_map(&self) -> &SMatrix<f64, NJ, NS> {
        &self.regulation_map
    }

    /// Appendix B-A: r = −B_r† A_r ζ^d.
    #[inline]
    pub fn regulation_signal(&self, zeta_desired: &JointState) -> JointVector {
        self.regulation_map * zeta_desired
    }

    /// Eq. 11: ζ̇_r = A_r ζ_r + B_r r.
    #[inline]
    pub fn derivative(&self, zeta_r: &JointState, r: &JointVector) -> JointState {
        self.a_r * zeta_r + self.b_r * r
    }

    /// One step of Eq. 11 by Heun's method (explicit trapezoid, second order) over `dt`.
    #[inline]
    pub fn integrate(&self, zeta_r: &mut JointState, r: &JointVector, dt: f64) {
        let k1 = self.derivative(zeta_r, r);
        let pred = *zeta_r + k1 * dt;
        let k2 = self.derivative(&pred, r);
        *zeta_r += (k1 + k2) * (0.5 * dt);
    }
}
