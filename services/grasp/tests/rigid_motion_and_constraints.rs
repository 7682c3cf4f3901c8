//! Property tests on random synthetic grasps: every returned λ satisfies every constraint of
//! Eq. 15; η is invariant to a rigid motion of the whole grasp (contacts, frames, COM, plane);
//! the in-place reused solver agrees with a fresh one.

mod common;

use common::*;
use handsync_grasp::{
    ContactFrame, ForceClosureSolver, Friction, GraspOutcome, GraspProblem, GraspSolution,
    SolverOptions, SolverReuse, solve_force_closure,
};
use nalgebra::Vector3;
use proptest::prelude::*;

/// Contacts on a sphere (spatial) or circle (planar) of radius 3 cm around the origin, normals
/// inward with a tilt of up to ~50°, in random directions.
fn random_grasp(
    planar_case: bool,
    n: usize,
    dirs: &[(f64, f64, f64, f64)],
    mu: f64,
) -> GraspProblem {
    let contacts: Vec<ContactFrame> = dirs[..n]
        .iter()
        .map(|&(az, el, tilt_a, tilt_b)| {
            let el = if planar_case { 0.0 } else { el };
            let dir = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
            let p = dir * 0.03;
            let tilt = if planar_case {
                Vector3::new(-az.sin(), az.cos(), 0.0) * tilt_a
            } else {
                Vector3::new(tilt_a, tilt_b, 0.3 * tilt_a)
            };
            let normal = -dir + tilt - dir * tilt.dot(&dir);
            if planar_case {
                ContactFrame::from_normal_in_plane(p, normal, Vector3::z()).unwrap()
            } else {
                ContactFrame::from_normal(p, normal).unwrap()
            }
        })
        .collect();
    let com = Vector3::new(0.002, -0.001, 0.0);
    let f = Friction::exact(mu).unwrap();
    if planar_case {
        GraspProblem::planar(contacts, com, f)
            .plane_normal(Vector3::z())
            .build()
            .unwrap()
    } else {
        GraspProblem::spatial(contacts, com, f).build().unwrap()
    }
}

fn raw_eta(p: &GraspProblem, s: &GraspSolution) -> Option<f64> {
    s.primal.get(3 * p.n_contacts()).copied()
}

fn dir_strategy() -> impl Strategy<Value = Vec<(f64, f64, f64, f64)>> {
    prop::collection::vec(
        (
            0.0..std::f64::consts::TAU,
            -1.2..1.2f64,
            -1.0..1.0f64,
            -1.0..1.0f64,
        ),
        4,
    )
}

fn distinct(dirs: &[(f64, f64, f64, f64)], n: usize, planar_case: bool) -> bool {
    // keep contacts at least ~0.1 rad apart so the problem is not rejected as coincident
    (0..n).all(|a| {
        (a + 1..n).all(|b| {
            let (x, y) = (dirs[a], dirs[b]);
            let d_el = if planar_case { 0.0 } else { x.1 - y.1 };
            let d_az = (x.0 - y.0).rem_euclid(std::f64::consts::TAU);
            d_az.min(std::f64::consts::TAU - d_az) > 0.1 || d_el.abs() > 0.1
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn returned_lambda_satisfies_every_constraint(
        planar_case in any::<bool>(), n in 2usize..=4, dirs in dir_strategy(), mu in 0.1..1.5f64,
    ) {
        prop_assume!(distinct(&dirs, n, planar_case));
        let p = random_grasp(planar_case, n, &dirs, mu);
        let sol = solve_force_closure(&p).unwrap();
        match &sol.outcome {
            GraspOutcome::ForceClosure { .. } => {
                let eta = assert_constraints(&p, &sol);
                prop_assert!(eta <= p.pyramid().margin_bound(mu) + TOL);
            }
            GraspOutcome::NoForceClosure { contacts, .. } => prop_assert!(!contacts.is_empty()),
            GraspOutcome::SolverFailure(s) => prop_assert!(false, "solver failure {:?}", s),
        }
    }

    #[test]
    fn eta_is_invariant_to_rigid_motion(
        planar_case in any::<bool>(), n in 2usize..=4, dirs in dir_strategy(), mu in 0.1..1.5f64,
        axis in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64), angle in -3.1..3.1f64,
        shift in (-0.5..0.5f64, -0.5..0.5f64, -0.5..0.5f64),
    ) {
        prop_assume!(distinct(&dirs, n, planar_case));
        let axis = Vector3::new(axis.0, axis.1, axis.2);
        prop_assume!(axis.norm() > 0.1);
        let p = random_grasp(planar_case, n, &dirs, mu);
        let q = moved(&p, &rotation(axis, angle), &Vector3::new(shift.0, shift.1, shift.2));
        let (a, b) = (solve_force_closure(&p).unwrap(), solve_force_closure(&q).unwrap());
        prop_assert_eq!(a.outcome.is_force_closure(), b.outcome.is_force_closure());
        match (raw_eta(&p, &a), raw_eta(&q, &b)) {
            (Some(x), Some(y)) => prop_assert!((x - y).abs() < TOL, "eta {} vs {}", x, y),
            (None, None) => {}
            other => prop_assert!(false, "LP run in one case only: {:?}", other),
        }
    }

    #[test]
    fn reused_solver_agrees_with_fresh(
        planar_case in any::<bool>(), dirs in prop::collection::vec(dir_strategy(), 4), mu in 0.2..1.2f64,
    ) {
        let n = 3;
        let mut reused = ForceClosureSolver::new(SolverOptions { reuse: SolverReuse::InPlace, ..Default::default() }).unwrap();
        let mut solved = 0;
        for d in &dirs {
            if !distinct(d, n, planar_case) { continue; }
            let p = random_grasp(planar_case, n, d, mu);
            let fresh = solve_force_closure(&p).unwrap();
            let r = reused.solve(&p).unwrap();
            prop_assert_eq!(fresh.outcome.is_force_closure(), r.outcome.is_force_closure());
            if let (Some(x), Some(y)) = (raw_eta(&p, &fresh), raw_eta(&p, r)) {
                prop_assert!((x - y).abs() < TOL, "eta {} vs {}", x, y);
            }
            if solved > 0 && r.status.is_some() { prop_assert!(r.reused_solver); }
            if r.status.is_some() { solved += 1; }
            if r.outcome.is_force_closure() { assert_constraints(&p, r); }
        }
    }
}
