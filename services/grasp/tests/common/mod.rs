//! Shared helpers for the integration tests (synthetic grasps with known geometry).
#![allow(dead_code)]

use handsync_grasp::{
    ContactFrame, Friction, FrictionPyramid, GraspOutcome, GraspProblem, GraspSolution, MotionModel,
};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// Tolerance on LP constraints and on η comparisons (clarabel's default tolerances are 1e-8).
pub const TOL: f64 = 1e-6;

/// `n` contacts evenly spaced on a circle of radius `r` in the x-y plane around `center`,
/// normals pointing to the centre, frames completed in the plane (t̂ in-plane, ô = +z).
pub fn ring_contacts(n: usize, r: f64, center: Vector3<f64>) -> Vec<ContactFrame> {
    (0..n)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            let p = center + Vector3::new(a.cos(), a.sin(), 0.0) * r;
            ContactFrame::from_normal_in_plane(p, center - p, Vector3::z()).unwrap()
        })
        .collect()
}

/// Two contacts at (±r, 0, 0), each normal tilted by `alpha` (rad) from the line joining
/// them, within the x-y plane (point-symmetric about the origin).
pub fn tilted_pair(r: f64, alpha: f64) -> Vec<ContactFrame> {
    let p1 = Vector3::new(-r, 0.0, 0.0);
    let n1 = Vector3::new(alpha.cos(), alpha.sin(), 0.0);
    vec![
        ContactFrame::from_normal_in_plane(p1, n1, Vector3::z()).unwrap(),
        ContactFrame::from_normal_in_plane(-p1, -n1, Vector3::z()).unwrap(),
    ]
}

pub fn planar(
    contacts: Vec<ContactFrame>,
    com: Vector3<f64>,
    mu: f64,
    facets: usize,
) -> GraspProblem {
    GraspProblem::planar(contacts, com, Friction::exact(mu).unwrap())
        .pyramid(FrictionPyramid::new(facets).unwrap())
        .plane_normal(Vector3::z())
        .build()
        .unwrap()
}

pub fn spatial(
    contacts: Vec<ContactFrame>,
    com: Vector3<f64>,
    mu: f64,
    facets: usize,
) -> GraspProblem {
    GraspProblem::spatial(contacts, com, Friction::exact(mu).unwrap())
        .pyramid(FrictionPyramid::new(facets).unwrap())
        .build()
        .unwrap()
}

/// Rebuild `problem` after the rigid motion x ↦ R x + t of contacts, frames, COM and plane.
pub fn moved(problem: &GraspProblem, rot: &Matrix3<f64>, t: &Vector3<f64>) -> GraspProblem {
    let contacts = problem
        .contacts()
        .iter()
        .map(|c| c.rotated(rot, t))
        .collect();
    let com = rot * problem.com() + t;
    let b = match problem.motion() {
        MotionModel::Planar => GraspProblem::planar(contacts, com, problem.friction())
            .plane_normal(rot * problem.virtual_frame().plane_normal()),
        MotionModel::Spatial => GraspProblem::spatial(contacts, com, problem.friction()),
    };
    b.pyramid(problem.pyramid()).build().unwrap()
}

pub fn rotation(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).into_inner()
}

/// Check every constraint of Eq. 15 on the returned λ, η; returns η.
pub fn assert_constraints(problem: &GraspProblem, sol: &GraspSolution) -> f64 {
    let GraspOutcome::ForceClosure { eta, lambda } = &sol.outcome else {
        panic!("expected force closure, got {:?}", sol.outcome);
    };
    let n = problem.n_contacts();
    assert_eq!(lambda.len(), n);
    let x = nalgebra::DVector::from_iterator(3 * n, lambda.iter().flat_map(|l| l.iter().copied()));
    // G and F are exposed, and they are the ones the problem defines
    assert!((&sol.grasp_matrix - problem.grasp_matrix()).norm() < 1e-14);
    assert!((&sol.friction_matrix - problem.friction_matrix()).norm() < 1e-14);
    let g = &sol.grasp_matrix * &x;
    assert!(g.amax() < TOL, "G lambda = {g}");
    let f = &sol.friction_matrix * &x;
    assert!(
        f.iter().all(|v| *v >= eta - TOL),
        "F lambda = {f}, eta = {eta}"
    );
    assert!(*eta > 0.0);
    let normal_sum: f64 = lambda.iter().map(|l| l.x).sum();
    assert!(normal_sum <= n as f64 + TOL, "e lambda = {normal_sum}");
    *eta
}
