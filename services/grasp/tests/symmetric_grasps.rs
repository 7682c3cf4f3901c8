//! Symmetric grasps: the optimum is known by symmetry. For any grasp η ≤ μ cos(π/m) (the facet
//! rows of F_i average to [μ cos(π/m), 0, 0] and eλ ≤ n_f); a symmetric grasp attains it with
//! λ_i = [1, 0, 0] (every contact pushes along its normal with unit force).

mod common;

use common::*;
use handsync_grasp::{FrictionPyramid, solve_force_closure};
use nalgebra::Vector3;

fn check_known_optimum(problem: &handsync_grasp::GraspProblem) {
    let sol = solve_force_closure(problem).unwrap();
    let eta = assert_constraints(problem, &sol);
    let bound = problem.pyramid().margin_bound(problem.friction().mu());
    assert!(
        (eta - bound).abs() < TOL,
        "eta {eta} vs mu cos(pi/m) = {bound}"
    );
    for l in sol.outcome.lambda().unwrap() {
        assert!(
            (l - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-4,
            "lambda_i = {l}"
        );
    }
}

#[test]
fn planar_three_finger_ring() {
    for mu in [0.2, 0.5, 1.0] {
        for m in [4, 6, 8] {
            check_known_optimum(&planar(
                ring_contacts(3, 0.04, Vector3::zeros()),
                Vector3::zeros(),
                mu,
                m,
            ));
        }
    }
}

#[test]
fn spatial_three_finger_ring() {
    for mu in [0.3, 0.8] {
        for m in [3, 4, 8] {
            check_known_optimum(&spatial(
                ring_contacts(3, 0.04, Vector3::zeros()),
                Vector3::zeros(),
                mu,
                m,
            ));
        }
    }
}

#[test]
fn spatial_four_finger_tetrahedron() {
    let r = 0.035;
    let verts = [
        Vector3::new(1.0, 1.0, 1.0),
        Vector3::new(1.0, -1.0, -1.0),
        Vector3::new(-1.0, 1.0, -1.0),
        Vector3::new(-1.0, -1.0, 1.0),
    ];
    let contacts = verts
        .iter()
        .map(|v| {
            let p = v.normalize() * r;
            handsync_grasp::ContactFrame::from_normal(p, -p).unwrap()
        })
        .collect();
    check_known_optimum(&spatial(contacts, Vector3::zeros(), 0.5, 4));
}

#[test]
fn the_ring_optimum_does_not_depend_on_where_the_com_is() {
    // Gλ = 0 does not involve the moment reference point; only its published coordinates move.
    let cs = ring_contacts(3, 0.04, Vector3::zeros());
    for com in [
        Vector3::new(0.01, -0.005, 0.0),
        Vector3::new(-0.01, 0.0, 0.003),
    ] {
        check_known_optimum(&planar(cs.clone(), com, 0.5, 4));
        check_known_optimum(&spatial(cs.clone(), com, 0.5, 4));
    }
}

#[test]
fn four_facets_give_mu_over_root_two() {
    let p = planar(
        ring_contacts(3, 0.04, Vector3::zeros()),
        Vector3::zeros(),
        0.6,
        4,
    );
    let eta = solve_force_closure(&p).unwrap().outcome.eta().unwrap();
    assert!((eta - 0.6 / 2f64.sqrt()).abs() < TOL);
    assert_eq!(p.pyramid(), FrictionPyramid::default());
}
