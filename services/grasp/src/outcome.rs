//! Explicit outcomes of the force-closure LP: a plan, a reasoned refusal, or a solver failure.

use std::time::Duration;

use nalgebra::{DMatrix, Vector3};

pub use clarabel::solver::SolverStatus;

/// What the grasp optimisation concluded. There is no "zero plan": either contact forces with
/// η > 0 come back, or the reason why not.
#[derive(Debug, Clone, PartialEq)]
pub enum GraspOutcome {
    /// Force closure: η > 0 and the contact forces λ_i = [f_n, f_t, f_o] (contact frames).
    ForceClosure {
        /// Margin η of Eq. 15: the smallest facet slack of any contact, F λ ≥ η 1.
        eta: f64,
        /// λ_i per contact, in input order.
        lambda: Vec<Vector3<f64>>,
    },
    /// The contacts cannot force-close the object.
    NoForceClosure {
        /// Why.
        reason: NoForceClosureReason,
        /// The contacts concerned (see [`NoForceClosureReason`]).
        contacts: Vec<usize>,
    },
    /// clarabel stopped without an optimal solution (the LP is always feasible and bounded, so
    /// this is a numerical failure).
    SolverFailure(SolverStatus),
}

/// Why a grasp is not force closure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NoForceClosureReason {
    /// The LP optimum is η ≈ 0: no internal force presses every contact strictly inside its
    /// friction cone (e.g. all normals in one half-space, or friction too low for the contact
    /// angles). The listed contacts are those whose optimal force lies on the boundary of the
    /// linearised cone (smallest facet slack ≤ tolerance); at η = 0 the interior-point solution
    /// lies in the relative interior of the optimal face, so these contacts are on the
    /// boundary in every optimal solution.
    ZeroMargin {
        /// The optimum found (≤ tolerance).
        eta: f64,
    },
    /// G is not surjective: some object wrench cannot be produced by any contact forces, so no
    /// internal force can make the grasp force closure (e.g. two hard-finger contacts in 3-D
    /// cannot resist a moment about the line through them). All contacts are listed. The LP
    /// is not solved in this case.
    GraspMatrixRankDeficient {
        /// Numerical rank of G.
        rank: usize,
        /// Wrench dimension (3 planar, 6 spatial).
        required: usize,
    },
}

impl GraspOutcome {
    /// η when force closure was found.
    pub fn eta(&self) -> Option<f64> {
        match self {
            Self::ForceClosure { eta, .. } => Some(*eta),
            _ => None,
        }
    }

    /// λ when force closure was found.
    pub fn lambda(&self) -> Option<&[Vector3<f64>]> {
        match self {
            Self::ForceClosure { lambda, .. } => Some(lambda),
            _ => None,
        }
    }

    /// Whether force closure was found.
    pub fn is_force_closure(&self) -> bool {
        matches!(self, Self::ForceClosure { .. })
    }
}

/// Wall-clock cost of one solve, measured with `std::time::Instant`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveTiming {
    /// Building G, F, the LP data and the clarabel solver (or updating it in place).
    pub setup: Duration,
    /// `clarabel` `solve()` alone.
    pub solve: Duration,
}

impl SolveTiming {
    /// setup + solve.
    pub fn total(&self) -> Duration {
        self.setup + self.solve
    }
}

/// Everything one solve produced, including the LP data for audit.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspSolution {
    /// The conclusion.
    pub outcome: GraspOutcome,
    /// clarabel's status; `None` when the LP was not run (rank-deficient G).
    pub status: Option<SolverStatus>,
    /// G of the LP (wrench_dim × 3 n_f); variables ordered λ_1, …, λ_{n_f}.
    pub grasp_matrix: DMatrix<f64>,
    /// F of the LP (m n_f × 3 n_f).
    pub friction_matrix: DMatrix<f64>,
    /// Raw primal solution [λ; η] as returned by clarabel (empty when the LP was not run).
    pub primal: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Setup and solve time.
    pub timing: SolveTiming,
    /// Whether this solve updated an existing clarabel solver in place (else built a new one).
    pub reused_solver: bool,
}

impl GraspSolution {
    pub(crate) fn empty() -> Self {
        Self {
            outcome: GraspOutcome::SolverFailure(SolverStatus::Unsolved),
            status: None,
            grasp_matrix: DMatrix::zeros(0, 0),
            friction_matrix: DMatrix::zeros(0, 0),
            primal: Vec::new(),
            iterations: 0,
            timing: SolveTiming::default(),
            reused_solver: false,
        }
    }
}
