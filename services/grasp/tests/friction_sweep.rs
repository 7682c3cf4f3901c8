//! Friction sweeps: enlarging μ only relaxes Fλ ≥ η (f_n ≥ 0 in the cone), so η(μ) is
//! non-decreasing; μ = μ_n − tan(ε_nm) enters exactly through F.

mod common;

use common::*;
use handsync_grasp::{
    ContactFrame, Friction, FrictionPyramid, GraspError, GraspProblem, TABLE_IV_NORMAL_ERROR_DEG,
    solve_force_closure,
};
use nalgebra::Vector3;

/// An irregular three-finger grasp (thumb opposing index and middle), synthetic geometry.
fn thumb_index_middle() -> Vec<ContactFrame> {
    let ps = [
        Vector3::new(0.035, 0.0, 0.0),
        Vector3::new(-0.02, 0.025, 0.004),
        Vector3::new(-0.025, -0.018, -0.003),
    ];
    let ns = [
        Vector3::new(-1.0, 0.3, 0.1),
        Vector3::new(0.5, -1.0, 0.0),
        Vector3::new(0.8, 0.9, 0.1),
    ];
    ps.iter()
        .zip(ns.iter())
        .map(|(p, n)| ContactFrame::from_normal(*p, *n).unwrap())
        .collect()
}

fn eta_or_zero(p: &GraspProblem) -> f64 {
    let sol = solve_force_closure(p).unwrap();
    match sol.outcome.eta() {
        Some(_) => assert_constraints(p, &sol),
        None => {
            assert!(sol.status.is_none() || sol.primal[3 * p.n_contacts()] < TOL);
            0.0
        }
    }
}

fn sweep(make: impl Fn(f64) -> GraspProblem) -> Vec<f64> {
    let mus: Vec<f64> = (1..=16).map(|k| 0.05 * k as f64).collect();
    let etas: Vec<f64> = mus.iter().map(|&mu| eta_or_zero(&make(mu))).collect();
    for w in etas.windows(2) {
        assert!(
            w[1] >= w[0] - TOL,
            "eta decreased along the sweep: {etas:?}"
        );
    }
    etas
}

#[test]
fn planar_sweep_is_non_decreasing_and_crosses_into_force_closure() {
    let etas = sweep(|mu| {
        GraspProblem::planar(
            thumb_index_middle(),
            Vector3::new(0.0, 0.0, 0.0),
            Friction::exact(mu).unwrap(),
        )
        .build()
        .unwrap()
    });
    assert!(etas.last().copied().unwrap() > 0.1, "{etas:?}");
}

#[test]
fn spatial_sweep_is_non_decreasing() {
    for m in [4, 8] {
        let etas = sweep(|mu| {
            GraspProblem::spatial(
                thumb_index_middle(),
                Vector3::zeros(),
                Friction::exact(mu).unwrap(),
            )
            .pyramid(FrictionPyramid::new(m).unwrap())
            .build()
            .unwrap()
        });
        assert!(etas.iter().any(|e| *e > 0.0));
    }
}

#[test]
fn tilted_pair_sweep_switches_on_at_the_friction_angle() {
    let alpha = 20f64.to_radians(); // tan α = 0.364
    let etas = sweep(|mu| planar(tilted_pair(0.03, alpha), Vector3::zeros(), mu, 4));
    for (k, eta) in etas.iter().enumerate() {
        let mu = 0.05 * (k + 1) as f64;
        let expect = (mu - alpha.tan()).max(0.0) / 2f64.sqrt();
        assert!((eta - expect).abs() < 1e-5, "mu {mu}: {eta} vs {expect}");
    }
}

#[test]
fn normal_error_lowers_the_margin_through_mu() {
    let cs = ring_contacts(3, 0.04, Vector3::zeros());
    let mu_n = 0.5;
    let exact = GraspProblem::planar(cs.clone(), Vector3::zeros(), Friction::exact(mu_n).unwrap())
        .build()
        .unwrap();
    let eps = TABLE_IV_NORMAL_ERROR_DEG.to_radians();
    let with_error = GraspProblem::planar(cs, Vector3::zeros(), Friction::new(mu_n, eps).unwrap())
        .build()
        .unwrap();
    let (a, b) = (eta_or_zero(&exact), eta_or_zero(&with_error));
    assert!((a - mu_n / 2f64.sqrt()).abs() < TOL);
    assert!((b - (mu_n - eps.tan()) / 2f64.sqrt()).abs() < TOL);
}

#[test]
fn friction_at_or_below_zero_is_rejected() {
    assert!(matches!(
        Friction::new(0.1, 0.2),
        Err(GraspError::NonPositiveFriction { .. })
    ));
    let e = Friction::new(0.05, TABLE_IV_NORMAL_ERROR_DEG.to_radians()).unwrap_err();
    assert!(e.to_string().contains("<= 0"), "{e}");
}
