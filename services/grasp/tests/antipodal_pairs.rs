//! Antipodal and near-antipodal pairs. Two forces in equilibrium must be equal, opposite and
//! along the line joining the contacts, so with normals tilted by α from that line:
//! f_n = 1, |f_t| = tan α and η = cos(π/m) (μ − tan α) when tan α < μ, else no force closure.

mod common;

use common::*;
use handsync_grasp::{GraspOutcome, NoForceClosureReason, solve_force_closure};
use nalgebra::Vector3;

#[test]
fn planar_antipodal_pair_is_force_closure() {
    for m in [4, 6, 8] {
        let p = planar(tilted_pair(0.03, 0.0), Vector3::zeros(), 0.5, m);
        let sol = solve_force_closure(&p).unwrap();
        let eta = assert_constraints(&p, &sol);
        assert!((eta - p.pyramid().margin_bound(0.5)).abs() < TOL);
    }
}

#[test]
fn tilted_pair_margin_shrinks_with_tan_alpha() {
    let mu = 0.6;
    for alpha_deg in [5.0f64, 15.0, 25.0, 30.0] {
        let alpha = alpha_deg.to_radians();
        for m in [4, 8] {
            let p = planar(tilted_pair(0.03, alpha), Vector3::zeros(), mu, m);
            let sol = solve_force_closure(&p).unwrap();
            let eta = assert_constraints(&p, &sol);
            let expect = (std::f64::consts::PI / m as f64).cos() * (mu - alpha.tan());
            assert!(
                (eta - expect).abs() < 1e-5,
                "alpha {alpha_deg}: eta {eta}, expected {expect}"
            );
            let l = sol.outcome.lambda().unwrap();
            for li in l {
                assert!(
                    (li.x - 1.0).abs() < 1e-4
                        && (li.y.abs() - alpha.tan()).abs() < 1e-4
                        && li.z.abs() < 1e-4
                );
            }
        }
    }
}

#[test]
fn pair_tilted_past_the_friction_angle_is_not_force_closure() {
    let mu = 0.4; // friction angle 21.8°
    let p = planar(
        tilted_pair(0.03, 30f64.to_radians()),
        Vector3::zeros(),
        mu,
        4,
    );
    let sol = solve_force_closure(&p).unwrap();
    match sol.outcome {
        GraspOutcome::NoForceClosure {
            reason: NoForceClosureReason::ZeroMargin { eta },
            contacts,
        } => {
            assert!(eta.abs() < TOL);
            assert_eq!(contacts, vec![0, 1]);
        }
        other => panic!("expected ZeroMargin, got {other:?}"),
    }
}

#[test]
fn spatial_antipodal_pair_cannot_resist_moment_about_its_axis() {
    let p = spatial(tilted_pair(0.03, 0.0), Vector3::zeros(), 0.5, 4);
    let sol = solve_force_closure(&p).unwrap();
    assert_eq!(
        sol.outcome,
        GraspOutcome::NoForceClosure {
            reason: NoForceClosureReason::GraspMatrixRankDeficient {
                rank: 5,
                required: 6
            },
            contacts: vec![0, 1],
        }
    );
    assert_eq!(sol.status, None, "the LP is not run for a rank-deficient G");
    assert_eq!(sol.grasp_matrix.shape(), (6, 6));
}
