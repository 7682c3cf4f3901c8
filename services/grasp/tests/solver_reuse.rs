//! The steady-state path: one solver updated in place while the problem keeps its shape,
//! rebuilt when the shape (n_f, planar/spatial, facets) changes; answers equal the fresh ones.

mod common;

use common::*;
use handsync_grasp::{
    ForceClosureSolver, GraspProblem, SolverOptions, SolverReuse, solve_force_closure,
};
use nalgebra::Vector3;

fn check(solver: &mut ForceClosureSolver, p: &GraspProblem, expect_reused: bool) {
    let fresh = solve_force_closure(p).unwrap();
    let sol = solver.solve(p).unwrap();
    assert_eq!(sol.reused_solver, expect_reused);
    assert!(!fresh.reused_solver);
    assert_eq!(sol.grasp_matrix, fresh.grasp_matrix);
    assert_eq!(sol.friction_matrix, fresh.friction_matrix);
    let (a, b) = (assert_constraints(p, sol), assert_constraints(p, &fresh));
    assert!((a - b).abs() < TOL, "in-place {a} vs fresh {b}");
}

#[test]
fn in_place_updates_until_the_shape_changes() {
    let mut s = ForceClosureSolver::new(SolverOptions {
        reuse: SolverReuse::InPlace,
        ..Default::default()
    })
    .unwrap();
    let ring3 = |r: f64, mu: f64| {
        planar(
            ring_contacts(3, r, Vector3::zeros()),
            Vector3::zeros(),
            mu,
            4,
        )
    };
    check(&mut s, &ring3(0.04, 0.5), false);
    check(&mut s, &ring3(0.03, 0.9), true);
    check(
        &mut s,
        &planar(tilted_pair(0.03, 0.2), Vector3::zeros(), 0.6, 4),
        false,
    );
    let pair = planar(tilted_pair(0.03, 0.1), Vector3::zeros(), 0.6, 4);
    check(&mut s, &pair, true);
    check(
        &mut s,
        &spatial(
            ring_contacts(3, 0.04, Vector3::zeros()),
            Vector3::zeros(),
            0.5,
            4,
        ),
        false,
    );
    check(
        &mut s,
        &spatial(
            ring_contacts(3, 0.04, Vector3::zeros()),
            Vector3::zeros(),
            0.5,
            6,
        ),
        false,
    );
    check(
        &mut s,
        &spatial(
            ring_contacts(3, 0.05, Vector3::zeros()),
            Vector3::zeros(),
            0.7,
            6,
        ),
        true,
    );
    check(&mut s, &ring3(0.04, 0.5), false);
}

#[test]
fn fresh_mode_never_reuses() {
    let mut s = ForceClosureSolver::new(SolverOptions::default()).unwrap();
    let p = planar(
        ring_contacts(3, 0.04, Vector3::zeros()),
        Vector3::zeros(),
        0.5,
        4,
    );
    check(&mut s, &p, false);
    check(&mut s, &p, false);
}
