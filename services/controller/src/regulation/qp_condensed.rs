//! Eq. 23 in condensed form: the same QP as [`crate::QpRegulation`] (see regulation/qp.rs for
//! how Eq. 23 is read) with its equality constraints eliminated.
//!
//! The three equalities give r, q' and δ uniquely from q̇': q' = q + q̇' dt,
//! δ = J q̇' − ẋ^d, r = −B_r† A_r [q'; q̇']. Substituting them leaves a 4-variable QP
//!
//! ```text
//! min ½ q̇'ᵀ H q̇' + cᵀ q̇',   H = w₁ JᵀJ + (w₂ dt² + w₃) I,   c = −w₁ Jᵀ ẋ^d + w₂ dt (q − q̄)
//! s.t. max(−q̇_max, (q_lo − q)/dt) ≤ q̇' ≤ min(q̇_max, (q_hi − q)/dt)     (8 rows)
//! ```
//!
//! whose minimiser is the full problem's q̇' (the objectives differ by a constant), so both
//! forms return the same ζ^d and r (checked by a property test). The KKT system is 12 × 12
//! instead of 42 × 42. Built once; per cycle `update_P` (H's 10 upper-triangular entries,
//! pattern fixed), `update_q` (c) and `update_b` (the bounds); A = [I; −I] never changes.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, SupportedConeT};
use nalgebra::Matrix4;

use crate::error::{ControllerError, ensure_positive};
use crate::joint_control::reference_model::ReferenceModel;
use crate::regulation::pinv::DampedLeastSquares;
use crate::regulation::qp::{QpWeights, solve_checked, updatable_solver};
use crate::regulation::{RegulationInput, RegulationOutput, RegulationStatus, widened_limits};
use crate::types::{JOINTS_PER_FINGER as NJ, JointVector, joint_state};

/// Upper-triangular entries of a 4 × 4 matrix, column by column.
const UPPER: [(usize, usize); 10] = [
    (0, 0),
    (0, 1),
    (1, 1),
    (0, 2),
    (1, 2),
    (2, 2),
    (0, 3),
    (1, 3),
    (2, 3),
    (3, 3),
];

/// Eq. 23 with equalities eliminated, clarabel solver built once and updated in place.
#[doc(alias = "Eq. 23")]
pub struct CondensedQpRegulation {
    solver: DefaultSolver<f64>,
    weights: QpWeights,
    p_nz: Vec<f64>,
    q_vec: Vec<f64>,
    b: Vec<f64>,
    fallback: DampedLeastSquares,
}

impl std::fmt::Debug for CondensedQpRegulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CondensedQpRegulation")
            .field("weights", &self.weights)
            .finish_non_exhaustive()
    }
}

impl CondensedQpRegulation {
    /// Builds the solver once with these weights.
    pub fn new(weights: QpWeights, nominal_dt: f64) -> Result<Self, ControllerError> {
        weights.validate()?;
        ensure_positive(nominal_dt, "dt")?;
        let mut colptr = vec![0usize];
        let mut rowval = Vec::new();
        for col in 0..NJ {
            for row in 0..=col {
                rowval.push(row);
            }
            colptr.push(rowval.len());
        }
        // A representative H (identity-dominated) for the initial equilibration.
        let p_nz: Vec<f64> = UPPER
            .iter()
            .map(|&(i, j)| if i == j { 1e-3 } else { 1e-4 })
            .collect();
        let p = CscMatrix::new(NJ, NJ, colptr, rowval, p_nz.clone());
        // A = [I; −I].
        let a = CscMatrix::new(
            2 * NJ,
            NJ,
            (0..=NJ).map(|k| 2 * k).collect(),
            (0..NJ).flat_map(|k| [k, NJ + k]).collect(),
            (0..NJ).flat_map(|_| [1.0, -1.0]).collect(),
        );
        let q_vec = vec![0.0; NJ];
        let b = vec![1.0; 2 * NJ];
        let (solver, fallback) = updatable_solver(
            &p,
            &q_vec,
            &a,
            &b,
            &[SupportedConeT::NonnegativeConeT(2 * NJ)],
            &weights,
        )?;
        Ok(Self {
            solver,
            weights,
            p_nz,
            q_vec,
            b,
            fallback,
        })
    }

    /// The weights in use.
    pub fn weights(&self) -> &QpWeights {
        &self.weights
    }

    /// Clarabel's iteration count of the last solve.
    pub fn last_iterations(&self) -> u32 {
        self.solver.solution.iterations
    }

    /// ζ^d and r for one finger; falls back to the pseudo-inverse when the QP does not solve.
    pub fn solve(
        &mut self,
        model: &ReferenceModel,
        input: &RegulationInput<'_>,
    ) -> RegulationOutput {
        match self.try_solve(model, input) {
            Some(out) => out,
            None => {
                let mut out = self.fallback.solve(model, input);
                out.status = RegulationStatus::QpFallback;
                out
            }
        }
    }

    fn try_solve(
        &mut self,
        model: &ReferenceModel,
        input: &RegulationInput<'_>,
    ) -> Option<RegulationOutput> {
        let w = &self.weights;
        let dt = input.dt;
        let jac = input.jacobian;
        let h: Matrix4<f64> =
            jac.transpose() * jac * w.w1 + Matrix4::identity() * (w.w2 * dt * dt + w.w3);
        for (v, &(i, j)) in self.p_nz.iter_mut().zip(UPPER.iter()) {
            *v = h[(i, j)];
        }
        let c = -(jac.transpose() * input.x_dot_desired) * w.w1;
        let (lo, hi) = widened_limits(input.q, input.joint_limits);
        for k in 0..NJ {
            self.q_vec[k] = c[k] + w.w2 * dt * (input.q[k] - w.posture[k]);
            let ub = w.velocity_limit[k].min((hi[k] - input.q[k]) / dt);
            let lb = (-w.velocity_limit[k]).max((lo[k] - input.q[k]) / dt);
            self.b[k] = ub;
            self.b[NJ + k] = -lb;
        }
        self.solver.update_P(&self.p_nz).ok()?;
        self.solver.update_q(&self.q_vec).ok()?;
        self.solver.update_b(&self.b).ok()?;
        let (status, x) = solve_checked(&mut self.solver, NJ)?;
        let qd = JointVector::from_column_slice(x);
        let qp = input.q + qd * dt;
        let zeta_desired = joint_state(&qp, &qd);
        Some(RegulationOutput {
            r: model.regulation_signal(&zeta_desired),
            zeta_desired,
            task_residual: jac * qd - input.x_dot_desired,
            status,
        })
    }
}
