//! Appendix B-A, second form: the QP of Eq. 23, solved with clarabel.
//!
//! # How Eq. 23 is read
//! As printed, Eq. 23 minimises −w₁/2‖δ‖² − w₂/2‖q'‖², a concave objective that is unbounded
//! below (δ is free). We minimise its well-posed counterpart
//!
//! ```text
//! min  w₁/2 ‖δ‖² + w₂/2 ‖q' − q̄‖² + w₃/2 ‖q̇'‖²        over x = [r, q', q̇', δ] (15 variables)
//! s.t. r + B_r† A_r [q'; q̇'] = 0                         (4 rows, zero cone)
//!      J q̇' − δ = ẋ^d                                     (3 rows, zero cone)
//!      q' − q̇' dt = q                                     (4 rows, zero cone)
//!      q' ∈ [min(q_min, q), max(q_max, q)]                (8 rows, non-negative cone)
//!      q̇' ∈ [−q̇_max, q̇_max]                               (8 rows, non-negative cone)
//! ```
//!
//! * q̄ = 0 by default (the printed ‖q'‖²), settable (e.g. the middle of the joint range).
//!   The posture term biases the task: at equilibrium the task residual is δ ≈ −(w₂ dt/w₁)
//!   J⁺ᵀ(q' − q̄) outside J's null space. With ‖J‖ ≈ 0.05 m, w₂ = 1 gave a ≈ 5 mm steady
//!   offset (measured in the hand test); the default w₂ = 10⁻⁴ (w₁ = 1) makes it µm-sized.
//! * w₃ > 0 is ours: with n_j = 4 > d_x = 3, J has a null space in which only w₂ dt² ‖q̇'‖²
//!   would regularise q̇' (≈ 10⁻⁶ w₂ at 1 kHz), leaving the KKT system badly conditioned.
//!   With w₂ = 0 the QP's unconstrained optimum is exactly damped least squares with
//!   λ² = w₃/w₁, which is what the pinv/QP agreement test checks.
//! * The printed first constraint B_r r + A_r ζ' = 0 makes ζ' an equilibrium of Eq. 11; for
//!   any A_r whose first block row is the kinematic identity (d q/dt = q̇, ours) it forces
//!   q̇' = 0 and with it δ = −ẋ^d, i.e. no motion at all. We impose its least-squares
//!   projection on range(B_r), B_r†(B_r r + A_r ζ') = 0 ⇔ r = −B_r† A_r ζ', which is
//!   Appendix B-A's own formula for r; the two forms then differ only in the IK.
//! * The q' box is widened to contain the current q so that the QP stays feasible when a
//!   joint sits slightly past its limit (it never asks to move further out).
//!
//! # In-place updates
//! The solver is built once ([`QpRegulation::new`]); each cycle only values change:
//! A's 12 Jacobian entries and 4 `−dt` entries (via `update_A` with the full non-zero vector,
//! preserving the sparsity pattern) and b (`update_b`: ẋ^d, q and the bounds). P and q change
//! only when the weights or q̄ are set (`update_P`/`update_q`). Presolve and zero-dropping are
//! disabled, as clarabel requires for data updates; equilibration stays the one computed at
//! construction (clarabel reapplies it to updated data). Nothing is rebuilt per cycle.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use crate::error::{ControllerError, ensure_finite, ensure_positive};
use crate::joint_control::reference_model::ReferenceModel;
use crate::regulation::pinv::DampedLeastSquares;
use crate::regulation::{RegulationInput, RegulationOutput, RegulationStatus, widened_limits};
use crate::types::{JOINTS_PER_FINGER as NJ, JointVector, TaskVector, joint_state};

const N_VARS: usize = 3 * NJ + 3;
const N_EQ: usize = NJ + 3 + NJ;
const N_INEQ: usize = 4 * NJ;
const N_ROWS: usize = N_EQ + N_INEQ;
// Variable offsets.
const R: usize = 0;
const QP: usize = NJ;
const QD: usize = 2 * NJ;
const DELTA: usize = 3 * NJ;
// Row offsets.
const ROW_REG: usize = 0;
const ROW_TASK: usize = NJ;
const ROW_INT: usize = NJ + 3;
const ROW_QMAX: usize = N_EQ;
const ROW_QMIN: usize = N_EQ + NJ;
const ROW_VMAX: usize = N_EQ + 2 * NJ;
const ROW_VMIN: usize = N_EQ + 3 * NJ;

/// Weights and limits of the QP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpWeights {
    /// w₁ on ‖δ‖² (reaching ẋ^d).
    pub w1: f64,
    /// w₂ on ‖q' − q̄‖² (the posture term).
    pub w2: f64,
    /// w₃ on ‖q̇'‖² (our regulariser, see the module documentation).
    pub w3: f64,
    /// q̄.
    pub posture: [f64; NJ],
    /// |q̇'ⱼ| limits, rad/s.
    pub velocity_limit: [f64; NJ],
}

impl Default for QpWeights {
    fn default() -> Self {
        Self {
            w1: 1.0,
            w2: 1e-4,
            w3: 1e-4,
            posture: [0.0; NJ],
            velocity_limit: [3.0; NJ],
        }
    }
}

impl QpWeights {
    pub(crate) fn validate(&self) -> Result<(), ControllerError> {
        ensure_positive(self.w1, "w1")?;
        ensure_positive(self.w3, "w3")?;
        ensure_finite(&[self.w2], "w2")?;
        if self.w2 < 0.0 {
            return Err(ControllerError::InvalidParameter {
                name: "w2",
                reason: "must be >= 0",
            });
        }
        ensure_finite(&self.posture, "posture")?;
        for v in self.velocity_limit {
            ensure_positive(v, "velocity_limit")?;
        }
        Ok(())
    }
}

/// Eq. 23 with a clarabel solver built once and updated in place every cycle.
#[doc(alias = "Eq. 23")]
pub struct QpRegulation {
    solver: DefaultSolver<f64>,
    weights: QpWeights,
    /// A's non-zeros, column-major in the pattern built by [`QpRegulation::new`].
    a_nz: Vec<f64>,
    /// Index in `a_nz` of J[(row, col)].
    jac_index: [[usize; NJ]; 3],
    /// Index in `a_nz` of the −dt entry of column q̇'ⱼ.
    dt_index: [usize; NJ],
    b: Vec<f64>,
    q_vec: Vec<f64>,
    p_nz: Vec<f64>,
    last_dt: f64,
    fallback: DampedLeastSquares,
}

impl std::fmt::Debug for QpRegulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpRegulation")
            .field("weights", &self.weights)
            .finish_non_exhaustive()
    }
}

/// Clarabel settings of both QP forms: no printing; presolve and zero-dropping off (required
/// for in-place data updates); iterative refinement off (measured: full-form p50 per hand
/// cycle 163 → 109 µs on the shared 2-core dev machine; the KKT solves stay accurate to the
/// static regularisation, 1e-8, and the constraint/agreement tests pass at 1e-6).
pub(crate) fn settings() -> Result<DefaultSettings<f64>, ControllerError> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .iterative_refinement_enable(false)
        .max_iter(50)
        .build()
        .map_err(|e| ControllerError::QpSetup(format!("settings: {e}")))
}

/// Clarabel's solver for this problem, built once with [`settings`], which every cycle then
/// updates in place (refused if clarabel would not allow data updates), and the
/// pseudo-inverse fallback of the same weights for a cycle whose solve fails.
pub(crate) fn updatable_solver(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    weights: &QpWeights,
) -> Result<(DefaultSolver<f64>, DampedLeastSquares), ControllerError> {
    let solver = DefaultSolver::new(p, q, a, b, cones, settings()?)
        .map_err(|e| ControllerError::QpSetup(format!("{e}")))?;
    if !solver.is_data_update_allowed() {
        return Err(ControllerError::QpSetup(
            "clarabel refuses in-place data updates".into(),
        ));
    }
    let fallback =
        DampedLeastSquares::new((weights.w3 / weights.w1).sqrt(), weights.velocity_limit)?;
    Ok((solver, fallback))
}

/// Solves; the status and the solution when clarabel solved (or almost solved) the problem
/// and the solution has `n_vars` finite entries, `None` otherwise (the caller falls back).
pub(crate) fn solve_checked(
    solver: &mut DefaultSolver<f64>,
    n_vars: usize,
) -> Option<(RegulationStatus, &[f64])> {
    solver.solve();
    let status = match solver.solution.status {
        SolverStatus::Solved => RegulationStatus::QpSolved,
        SolverStatus::AlmostSolved => RegulationStatus::QpAlmostSolved,
        _ => return None,
    };
    let x = &solver.solution.x;
    (x.len() == n_vars && x.iter().all(|v| v.is_finite())).then_some((status, x.as_slice()))
}

impl QpRegulation {
    /// Builds the solver once for this reference model (B_r† A_r enters A) and these weights.
    /// `nominal_dt` is the control period the matrix is first built with.
    pub fn new(
        model: &ReferenceModel,
        weights: QpWeights,
        nominal_dt: f64,
    ) -> Result<Self, ControllerError> {
        weights.validate()?;
        ensure_positive(nominal_dt, "dt")?;
        let m = model.regulation_map(); // −B_r† A_r
        // Columns, each a list of (row, value) in increasing row order.
        let mut colptr = Vec::with_capacity(N_VARS + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        let mut jac_index = [[0usize; NJ]; 3];
        let mut dt_index = [0usize; NJ];
        colptr.push(0);
        // r columns: row ROW_REG + k, value 1.
        for k in 0..NJ {
            rowval.push(ROW_REG + k);
            nzval.push(1.0);
            colptr.push(rowval.len());
        }
        // q' columns.
        for k in 0..NJ {
            for row in 0..NJ {
                rowval.push(ROW_REG + row);
                nzval.push(-m[(row, k)]); // + B_r† A_r
            }
            rowval.push(ROW_INT + k);
            nzval.push(1.0);
            rowval.push(ROW_QMAX + k);
            nzval.push(1.0);
            rowval.push(ROW_QMIN + k);
            nzval.push(-1.0);
            colptr.push(rowval.len());
        }
        // q̇' columns.
        for k in 0..NJ {
            for row in 0..NJ {
                rowval.push(ROW_REG + row);
                nzval.push(-m[(row, NJ + k)]);
            }
            for (a, idx) in jac_index.iter_mut().enumerate() {
                rowval.push(ROW_TASK + a);
                idx[k] = nzval.len();
                // A representative non-zero value; replaced every cycle.
                nzval.push(0.05);
            }
            rowval.push(ROW_INT + k);
            dt_index[k] = nzval.len();
            nzval.push(-nominal_dt);
            rowval.push(ROW_VMAX + k);
            nzval.push(1.0);
            rowval.push(ROW_VMIN + k);
            nzval.push(-1.0);
            colptr.push(rowval.len());
        }
        // δ columns.
        for a in 0..3 {
            rowval.push(ROW_TASK + a);
            nzval.push(-1.0);
            colptr.push(rowval.len());
        }
        let a_nz = nzval.clone();
        let a = CscMatrix::new(N_ROWS, N_VARS, colptr, rowval, nzval);
        a.check_format()
            .map_err(|e| ControllerError::QpSetup(format!("A: {e:?}")))?;

        let p_nz = Self::p_values(&weights);
        let p = CscMatrix::new(
            N_VARS,
            N_VARS,
            (0..=N_VARS).collect(),
            (0..N_VARS).collect(),
            p_nz.clone(),
        );
        let q_vec = Self::q_values(&weights);
        let mut b = vec![0.0; N_ROWS];
        for k in 0..NJ {
            b[ROW_QMAX + k] = 1.0;
            b[ROW_QMIN + k] = 1.0;
            b[ROW_VMAX + k] = weights.velocity_limit[k];
            b[ROW_VMIN + k] = weights.velocity_limit[k];
        }
        let cones = [
            SupportedConeT::ZeroConeT(N_EQ),
            SupportedConeT::NonnegativeConeT(N_INEQ),
        ];
        let (solver, fallback) = updatable_solver(&p, &q_vec, &a, &b, &cones, &weights)?;
        Ok(Self {
            solver,
            weights,
            a_nz,
            jac_index,
            dt_index,
            b,
            q_vec,
            p_nz,
            last_dt: nominal_dt,
            fallback,
        })
    }

    fn p_values(w: &QpWeights) -> Vec<f64> {
        let mut p = vec![0.0; N_VARS];
        for k in 0..NJ {
            p[QP + k] = w.w2;
            p[QD + k] = w.w3;
        }
        for a in 0..3 {
            p[DELTA + a] = w.w1;
        }
        p[R..R + NJ].fill(0.0);
        p
    }

    fn q_values(w: &QpWeights) -> Vec<f64> {
        let mut q = vec![0.0; N_VARS];
        for k in 0..NJ {
            q[QP + k] = -w.w2 * w.posture[k];
        }
        q
    }

    /// The weights in use.
    pub fn weights(&self) -> &QpWeights {
        &self.weights
    }

    /// Changes the weights and q̄ in place (P and q updated, velocity bounds taken next cycle).
    pub fn set_weights(&mut self, weights: QpWeights) -> Result<(), ControllerError> {
        weights.validate()?;
        self.p_nz = Self::p_values(&weights);
        self.q_vec = Self::q_values(&weights);
        self.solver
            .update_P(&self.p_nz)
            .map_err(|e| ControllerError::QpSetup(format!("update_P: {e}")))?;
        self.solver
            .update_q(&self.q_vec)
            .map_err(|e| ControllerError::QpSetup(format!("update_q: {e}")))?;
        self.fallback =
            DampedLeastSquares::new((weights.w3 / weights.w1).sqrt(), weights.velocity_limit)?;
        self.weights = weights;
        Ok(())
    }

    /// ζ^d and r for one finger; falls back to the pseudo-inverse when the QP does not solve.
    pub fn solve(
        &mut self,
        model: &ReferenceModel,
        input: &RegulationInput<'_>,
    ) -> RegulationOutput {
        match self.try_solve(input) {
            Some(out) => out,
            None => {
                let mut out = self.fallback.solve(model, input);
                out.status = RegulationStatus::QpFallback;
                out
            }
        }
    }

    fn try_solve(&mut self, input: &RegulationInput<'_>) -> Option<RegulationOutput> {
        let jac = input.jacobian;
        for a in 0..3 {
            for k in 0..NJ {
                self.a_nz[self.jac_index[a][k]] = jac[(a, k)];
            }
        }
        if input.dt != self.last_dt {
            for k in 0..NJ {
                self.a_nz[self.dt_index[k]] = -input.dt;
            }
            self.last_dt = input.dt;
        }
        self.solver.update_A(&self.a_nz).ok()?;
        let (lo, hi) = widened_limits(input.q, input.joint_limits);
        for row in 0..NJ {
            self.b[ROW_REG + row] = 0.0;
        }
        for a in 0..3 {
            self.b[ROW_TASK + a] = input.x_dot_desired[a];
        }
        for k in 0..NJ {
            self.b[ROW_INT + k] = input.q[k];
            self.b[ROW_QMAX + k] = hi[k];
            self.b[ROW_QMIN + k] = -lo[k];
            self.b[ROW_VMAX + k] = self.weights.velocity_limit[k];
            self.b[ROW_VMIN + k] = self.weights.velocity_limit[k];
        }
        self.solver.update_b(&self.b).ok()?;
        let (status, x) = solve_checked(&mut self.solver, N_VARS)?;
        let r = JointVector::from_column_slice(&x[R..R + NJ]);
        let qp = JointVector::from_column_slice(&x[QP..QP + NJ]);
        let qd = JointVector::from_column_slice(&x[QD..QD + NJ]);
        let delta = TaskVector::from_column_slice(&x[DELTA..DELTA + 3]);
        Some(RegulationOutput {
            r,
            zeta_desired: joint_state(&qp, &qd),
            task_residual: delta,
            status,
        })
    }

    /// Clarabel's iteration count of the last solve.
    pub fn last_iterations(&self) -> u32 {
        self.solver.solution.iterations
    }
}
