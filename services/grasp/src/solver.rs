//! Solving Eq. 15 with clarabel, fresh or with the solver reused and updated in place.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, Matrix6, SymmetricEigen, Vector3};

use crate::error::{GraspError, check_positive};
use crate::lp::LpLayout;
use crate::outcome::{GraspOutcome, GraspSolution, NoForceClosureReason};
use crate::problem::GraspProblem;

/// How the clarabel solver is handled between solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverReuse {
    /// Build a new clarabel solver for every problem (clarabel default settings, verbose off).
    Fresh,
    /// Keep the clarabel solver and overwrite A's values in place when the next problem has the
    /// same shape (n_f, planar/spatial, facets); rebuild otherwise. Needs presolve off (set
    /// here; every other setting is clarabel's default). clarabel keeps the equilibration
    /// scaling computed for the first problem of that shape.
    InPlace,
}

/// Solver options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Fresh or in-place reuse.
    pub reuse: SolverReuse,
    /// η at or below this counts as zero (no force closure). Default 1e-6.
    pub eta_tolerance: f64,
    /// G's rank counts eigenvalues of GGᵀ above this fraction of the largest (σ_min/σ_max
    /// above its square root). Default 1e-10.
    pub rank_tolerance: f64,
    /// Interior-point iteration limit; `None` keeps clarabel's default (200). A limit that is
    /// hit yields [`GraspOutcome::SolverFailure`], never a plan.
    pub max_iterations: Option<u32>,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            reuse: SolverReuse::Fresh,
            eta_tolerance: 1e-6,
            rank_tolerance: 1e-10,
            max_iterations: None,
        }
    }
}

/// Solves the force-closure LP (Eq. 15), keeping its buffers (and, with
/// [`SolverReuse::InPlace`], its clarabel solver) between calls.
///
/// Before the LP, G's rank is checked: rank < wrench dimension means no force closure
/// whatever λ ([`NoForceClosureReason::GraspMatrixRankDeficient`]); the LP then only decides
/// whether a strictly internal force exists (Murray, Li & Sastry ch. 5: force closure ⇔ G
/// surjective and an internal force in the interior of every friction cone).
///
/// Eq. 15: maximize η s.t. Gλ = 0, Fλ − 1η ≥ 0, η ≥ 0, eλ ≤ n_f, with e = [e_1 … e_{n_f}],
/// e_i = [1, 0, 0] (sum of normal forces). clarabel solves min ½xᵀPx + qᵀx s.t. Ax + s = b,
/// s ∈ K. Here x = [λ_1; …; λ_{n_f}; η] (3n_f + 1), P = 0, q = [0; −1], and the rows of A are
///
/// | rows              | A            | b   | cone         | meaning            |
/// |-------------------|--------------|-----|--------------|--------------------|
/// | d (3 or 6)        | [G, 0]       | 0   | zero         | Gλ = 0             |
/// | m n_f             | [−F, 1]      | 0   | non-negative | Fλ − 1η ≥ 0        |
/// | 1                 | [0, −1]      | 0   | non-negative | η ≥ 0              |
/// | 1                 | [e, 0]       | n_f | non-negative | eλ ≤ n_f           |
///
/// The sparsity pattern depends only on (n_f, d, m) and keeps every entry of G and of the
/// F_i blocks as a structural entry (even when its value is 0), so a new grasp of the same
/// shape is a pure value update of A (`DefaultSolver::update_A`).
#[doc(alias = "Eq. 15")]
pub struct ForceClosureSolver {
    options: SolverOptions,
    settings: DefaultSettings<f64>,
    layout: Option<LpLayout>,
    a: CscMatrix<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    clarabel: Option<DefaultSolver<f64>>,
    solution: GraspSolution,
}

impl ForceClosureSolver {
    /// A solver with these options.
    pub fn new(options: SolverOptions) -> Result<Self, GraspError> {
        check_positive(options.eta_tolerance, "eta tolerance")?;
        check_positive(options.rank_tolerance, "rank tolerance")?;
        let mut builder = DefaultSettingsBuilder::default();
        builder.verbose(false);
        if let Some(n) = options.max_iterations {
            builder.max_iter(n);
        }
        if options.reuse == SolverReuse::InPlace {
            builder.presolve_enable(false);
        }
        let settings = builder
            .build()
            .map_err(|e| GraspError::SolverSetup(e.to_string()))?;
        Ok(Self {
            options,
            settings,
            layout: None,
            a: CscMatrix::zeros((0, 0)),
            q: Vec::new(),
            b: Vec::new(),
            cones: Vec::new(),
            clarabel: None,
            solution: GraspSolution::empty(),
        })
    }

    /// The options in use.
    pub fn options(&self) -> &SolverOptions {
        &self.options
    }

    /// The last solution (also returned by [`ForceClosureSolver::solve`]).
    pub fn last_solution(&self) -> &GraspSolution {
        &self.solution
    }

    /// Solve Eq. 15 for `problem`.
    pub fn solve(&mut self, problem: &GraspProblem) -> Result<&GraspSolution, GraspError> {
        let t0 = Instant::now();
        let layout = LpLayout {
            n: problem.n_contacts(),
            d: problem.wrench_dim(),
            m: problem.pyramid().facets(),
        };
        let same_shape = self.layout == Some(layout);
        if !same_shape {
            self.resize(layout);
        }
        let sol = &mut self.solution;
        problem.fill_grasp_matrix(&mut sol.grasp_matrix);
        problem.fill_friction_matrix(&mut sol.friction_matrix);
        sol.primal.clear();
        sol.iterations = 0;
        sol.status = None;
        sol.reused_solver = false;
        let mut lambda = match std::mem::replace(
            &mut sol.outcome,
            GraspOutcome::SolverFailure(SolverStatus::Unsolved),
        ) {
            GraspOutcome::ForceClosure { lambda, .. } => lambda,
            _ => Vec::with_capacity(layout.n),
        };
        lambda.clear();

        let rank = numerical_rank(&sol.grasp_matrix, self.options.rank_tolerance);
        if rank < layout.d {
            sol.outcome = GraspOutcome::NoForceClosure {
                reason: NoForceClosureReason::GraspMatrixRankDeficient {
                    rank,
                    required: layout.d,
                },
                contacts: (0..layout.n).collect(),
            };
            sol.timing.setup = t0.elapsed();
            sol.timing.solve = Default::default();
            return Ok(&self.solution);
        }

        layout.write_values(&sol.grasp_matrix, &sol.friction_matrix, &mut self.a.nzval);
        let mut reused = false;
        if self.options.reuse == SolverReuse::InPlace
            && same_shape
            && let Some(s) = self.clarabel.as_mut()
        {
            reused = s.update_A(&self.a.nzval).is_ok();
        }
        if !reused {
            let p = CscMatrix::zeros((layout.n_vars(), layout.n_vars()));
            let s = DefaultSolver::new(
                &p,
                &self.q,
                &self.a,
                &self.b,
                &self.cones,
                self.settings.clone(),
            )
            .map_err(|e| GraspError::SolverSetup(e.to_string()))?;
            self.clarabel = Some(s);
        }
        let Some(clarabel) = self.clarabel.as_mut() else {
            return Err(GraspError::SolverSetup("no clarabel solver".into()));
        };
        let t1 = Instant::now();
        clarabel.solve();
        let t2 = Instant::now();

        let sol = &mut self.solution;
        sol.reused_solver = reused;
        sol.timing.setup = t1 - t0;
        sol.timing.solve = t2 - t1;
        let cs = &clarabel.solution;
        sol.status = Some(cs.status);
        sol.iterations = cs.iterations;
        sol.primal.extend_from_slice(&cs.x);
        sol.outcome = match cs.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => classify(
                &cs.x,
                &sol.friction_matrix,
                layout,
                self.options.eta_tolerance,
                lambda,
            ),
            status => GraspOutcome::SolverFailure(status),
        };
        Ok(&self.solution)
    }

    fn resize(&mut self, layout: LpLayout) {
        self.layout = Some(layout);
        self.a = layout.pattern();
        self.q = layout.q();
        self.b = layout.b();
        self.cones = layout.cones();
        self.clarabel = None;
        self.solution.grasp_matrix = DMatrix::zeros(layout.d, 3 * layout.n);
        self.solution.friction_matrix = DMatrix::zeros(layout.m * layout.n, 3 * layout.n);
        self.solution.primal = Vec::with_capacity(layout.n_vars());
    }
}

/// Solve one problem statelessly with a fresh clarabel solver.
#[doc(alias = "Eq. 15")]
pub fn solve_force_closure(problem: &GraspProblem) -> Result<GraspSolution, GraspError> {
    let mut solver = ForceClosureSolver::new(SolverOptions::default())?;
    solver.solve(problem)?;
    Ok(solver.solution)
}

fn classify(
    x: &[f64],
    f: &DMatrix<f64>,
    layout: LpLayout,
    eta_tol: f64,
    mut lambda: Vec<Vector3<f64>>,
) -> GraspOutcome {
    let eta = x[3 * layout.n];
    if eta > eta_tol {
        lambda.extend((0..layout.n).map(|i| Vector3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2])));
        return GraspOutcome::ForceClosure { eta, lambda };
    }
    let m = layout.m;
    let contacts = (0..layout.n)
        .filter(|&i| {
            let min_slack = (0..m)
                .map(|k| {
                    (0..3)
                        .map(|c| f[(m * i + k, 3 * i + c)] * x[3 * i + c])
                        .sum::<f64>()
                })
                .fold(f64::INFINITY, f64::min);
            min_slack <= eta_tol
        })
        .collect();
    GraspOutcome::NoForceClosure {
        reason: NoForceClosureReason::ZeroMargin { eta },
        contacts,
    }
}

/// Rank of G (d ≤ 6 rows) from the eigenvalues of GGᵀ, padded into a fixed 6×6 matrix.
fn numerical_rank(g: &DMatrix<f64>, rel_tol: f64) -> usize {
    let d = g.nrows();
    let mut ggt = Matrix6::zeros();
    for r in 0..d {
        for s in r..d {
            let v = g.row(r).dot(&g.row(s));
            ggt[(r, s)] = v;
            ggt[(s, r)] = v;
        }
    }
    let eig = SymmetricEigen::new(ggt).eigenvalues;
    let max = eig.iter().copied().fold(0.0, f64::max);
    if max <= 0.0 {
        return 0;
    }
    eig.iter().filter(|&&l| l > rel_tol * max).count()
}
