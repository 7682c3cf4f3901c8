//! Grasps that cannot be force-closed: η = 0 with the contacts named, never a zero plan.

mod common;

use common::*;
use handsync_grasp::{
    ContactFrame, ForceClosureSolver, GraspOutcome, NoForceClosureReason, SolverOptions,
    SolverStatus, solve_force_closure,
};
use nalgebra::Vector3;

/// Three fingers on the left face of a box (x = −0.02), all normals +x: every friction cone
/// lies in the half-space f_x > 0, so no internal force exists.
fn one_sided() -> Vec<ContactFrame> {
    [(0.01, 0.0), (-0.01, 0.01), (-0.01, -0.01)]
        .iter()
        .map(|&(y, z)| {
            ContactFrame::from_normal_in_plane(
                Vector3::new(-0.02, y, z),
                Vector3::x(),
                Vector3::z(),
            )
            .unwrap()
        })
        .collect()
}

fn expect_zero_margin(outcome: &GraspOutcome, contacts_expected: &[usize]) {
    match outcome {
        GraspOutcome::NoForceClosure {
            reason: NoForceClosureReason::ZeroMargin { eta },
            contacts,
        } => {
            assert!(eta.abs() < TOL, "eta = {eta}");
            assert_eq!(contacts, contacts_expected);
        }
        other => panic!("expected ZeroMargin, got {other:?}"),
    }
}

#[test]
fn all_normals_in_a_half_space_planar() {
    for mu in [0.3, 1.0, 3.0] {
        let p = planar(one_sided(), Vector3::zeros(), mu, 4);
        let sol = solve_force_closure(&p).unwrap();
        expect_zero_margin(&sol.outcome, &[0, 1, 2]);
        assert!(sol.outcome.lambda().is_none() && sol.outcome.eta().is_none());
        // the LP solution behind it carries no force at all
        assert!(
            sol.primal.iter().all(|v| v.abs() < 1e-5),
            "{:?}",
            sol.primal
        );
    }
}

#[test]
fn all_normals_in_a_half_space_spatial() {
    let mut cs = one_sided();
    cs.push(
        ContactFrame::from_normal(
            Vector3::new(-0.015, 0.0, -0.015),
            Vector3::new(1.0, 0.0, 1.0),
        )
        .unwrap(),
    );
    let p = spatial(cs, Vector3::zeros(), 0.5, 4);
    let sol = solve_force_closure(&p).unwrap();
    expect_zero_margin(&sol.outcome, &[0, 1, 2, 3]);
}

#[test]
fn only_the_contact_that_cannot_be_loaded_is_named() {
    // Spatial: an antipodal pair along x squeezes strictly inside its cones but cannot resist
    // a moment about x. Contact 2 at (0, r, 0) supplies that moment (G has rank 6), but its
    // normal is tilted 45° toward +z and μ = 0.3 (friction angle 16.7°), so every force in its
    // cone has f_z > 0 and an x-moment r f_z nobody can balance: it must carry zero force.
    let r = 0.03;
    let mut cs = tilted_pair(r, 0.0);
    let b = 45f64.to_radians();
    cs.push(
        ContactFrame::from_normal(
            Vector3::new(0.0, r, 0.0),
            Vector3::new(0.0, -b.cos(), b.sin()),
        )
        .unwrap(),
    );
    let p = spatial(cs, Vector3::zeros(), 0.3, 4);
    let sol = solve_force_closure(&p).unwrap();
    expect_zero_margin(&sol.outcome, &[2]);
    assert!(
        sol.primal[6..9].iter().all(|v| v.abs() < 1e-5),
        "contact 2 carries no force"
    );
    assert!(
        sol.primal[0] > 1e-3 && sol.primal[3] > 1e-3,
        "the pair squeezes"
    );
}

#[test]
fn two_parallel_fingers_pushing_the_same_way() {
    let cs = vec![
        ContactFrame::from_normal_in_plane(
            Vector3::new(-0.02, 0.01, 0.0),
            Vector3::x(),
            Vector3::z(),
        )
        .unwrap(),
        ContactFrame::from_normal_in_plane(
            Vector3::new(-0.02, -0.01, 0.0),
            Vector3::x(),
            Vector3::z(),
        )
        .unwrap(),
    ];
    let p = planar(cs, Vector3::zeros(), 0.5, 4);
    expect_zero_margin(&solve_force_closure(&p).unwrap().outcome, &[0, 1]);
}

#[test]
fn solver_that_stops_early_reports_failure_not_a_plan() {
    let p = planar(
        ring_contacts(3, 0.04, Vector3::zeros()),
        Vector3::zeros(),
        0.5,
        4,
    );
    let mut solver = ForceClosureSolver::new(SolverOptions {
        max_iterations: Some(1),
        ..Default::default()
    })
    .unwrap();
    let sol = solver.solve(&p).unwrap();
    assert_eq!(
        sol.outcome,
        GraspOutcome::SolverFailure(SolverStatus::MaxIterations)
    );
    assert!(sol.outcome.lambda().is_none());
    // with clarabel's default limit the same problem converges
    let sol = handsync_grasp::solve_force_closure(&p).unwrap();
    assert!(sol.outcome.is_force_closure());
}
