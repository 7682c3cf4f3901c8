//! The two IK paths of Appendix B-A: pseudo-inverse (DLS) and the QP of Eq. 23 (clarabel).

mod common;

use common::chain::SpatialChain;
use handsync_controller::{
    CondensedQpRegulation, DampedLeastSquares, FingerKinematics, JointVector, QpRegulation,
    QpWeights, ReferenceModel, RegulationInput, RegulationStatus, TaskVector,
};
use proptest::prelude::*;

const DT: f64 = 1e-3;

fn joint() -> impl Strategy<Value = JointVector> {
    (-0.4f64..0.4, 0.1f64..1.4, 0.1f64..1.5, 0.1f64..1.4)
        .prop_map(|(a, b, c, d)| JointVector::new(a, b, c, d))
}

fn task_velocity(max: f64) -> impl Strategy<Value = TaskVector> {
    (-max..max, -max..max, -max..max).prop_map(|(a, b, c)| TaskVector::new(a, b, c))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The QP's solution satisfies every constraint of Eq. 23 (as read, see regulation/qp.rs).
    #[test]
    fn qp_solution_satisfies_eq23_constraints(q in joint(), xd in task_velocity(0.5)) {
        let model = ReferenceModel::default();
        let weights = QpWeights::default();
        let mut qp = QpRegulation::new(&model, weights, DT).unwrap();
        let chain = SpatialChain::new(TaskVector::zeros());
        let jac = chain.jacobian(&q);
        let limits = chain.joint_limits();
        let input = RegulationInput { q: &q, jacobian: &jac, x_dot_desired: &xd, joint_limits: &limits, dt: DT };
        let out = qp.solve(&model, &input);
        prop_assert!(matches!(out.status, RegulationStatus::QpSolved | RegulationStatus::QpAlmostSolved),
            "status {:?}", out.status);
        let qp_ = out.zeta_desired.fixed_rows::<4>(0).into_owned();
        let qd_ = out.zeta_desired.fixed_rows::<4>(4).into_owned();
        let tol = 1e-6;
        // r + B_r† A_r ζ' = 0.
        prop_assert!((out.r - model.regulation_signal(&out.zeta_desired)).amax() < tol);
        // J q̇' = ẋ^d + δ.
        prop_assert!((jac * qd_ - xd - out.task_residual).amax() < tol);
        // q' − q̇' dt = q.
        prop_assert!((qp_ - qd_ * DT - q).amax() < tol);
        for j in 0..4 {
            prop_assert!(qp_[j] >= limits[j].0.min(q[j]) - tol && qp_[j] <= limits[j].1.max(q[j]) + tol);
            prop_assert!(qd_[j].abs() <= weights.velocity_limit[j] + tol);
        }
    }

    /// With w₂ = 0 and no active bound, the QP's optimum is damped least squares with
    /// λ² = w₃/w₁: both paths give the same ζ^d and r.
    #[test]
    fn pinv_and_qp_agree_when_unconstrained(q in joint(), xd in task_velocity(0.02)) {
        let model = ReferenceModel::default();
        let weights = QpWeights { w2: 0.0, ..QpWeights::default() };
        let mut qp = QpRegulation::new(&model, weights, DT).unwrap();
        let dls = DampedLeastSquares::new((weights.w3 / weights.w1).sqrt(), weights.velocity_limit).unwrap();
        let chain = SpatialChain::new(TaskVector::zeros());
        let jac = chain.jacobian(&q);
        let limits = chain.joint_limits();
        let input = RegulationInput { q: &q, jacobian: &jac, x_dot_desired: &xd, joint_limits: &limits, dt: DT };
        let a = dls.solve(&model, &input);
        let b = qp.solve(&model, &input);
        prop_assert_eq!(b.status, RegulationStatus::QpSolved);
        // Unconstrained: velocities well inside the limits.
        prop_assert!(a.zeta_desired.fixed_rows::<4>(4).amax() < 2.0);
        let scale = 1.0 + a.zeta_desired.amax();
        prop_assert!((a.zeta_desired - b.zeta_desired).amax() < 1e-5 * scale,
            "pinv {} vs qp {}", a.zeta_desired, b.zeta_desired);
        prop_assert!((a.r - b.r).amax() < 1e-5 * scale);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// The condensed QP (equalities eliminated) returns the full QP's ζ^d and r, bounds active
    /// or not, and satisfies the same bounds.
    #[test]
    fn condensed_qp_matches_full_qp(q in joint(), xd in task_velocity(0.6), dt in 1e-3f64..1e-2) {
        let model = ReferenceModel::default();
        let weights = QpWeights { w2: 0.5, posture: [0.1, 0.5, 0.5, 0.4], ..QpWeights::default() };
        let mut full = QpRegulation::new(&model, weights, 1e-3).unwrap();
        let mut cond = CondensedQpRegulation::new(weights, 1e-3).unwrap();
        let chain = SpatialChain::new(TaskVector::zeros());
        let jac = chain.jacobian(&q);
        let limits = chain.joint_limits();
        let input = RegulationInput { q: &q, jacobian: &jac, x_dot_desired: &xd, joint_limits: &limits, dt };
        let a = full.solve(&model, &input);
        let b = cond.solve(&model, &input);
        prop_assert_ne!(a.status, RegulationStatus::QpFallback);
        prop_assert_ne!(b.status, RegulationStatus::QpFallback);
        // Same optimal value of Eq. 23's objective (as read) to solver accuracy; the minimisers
        // agree to ~1e-3 where a bound is active along a weakly curved (w₃ = 1e-4) direction.
        let objective = |zd: &handsync_controller::JointState| {
            let qp_ = zd.fixed_rows::<4>(0).into_owned();
            let qd_ = zd.fixed_rows::<4>(4).into_owned();
            let post = JointVector::from_column_slice(&weights.posture);
            0.5 * weights.w1 * (jac * qd_ - xd).norm_squared()
                + 0.5 * weights.w2 * (qp_ - post).norm_squared()
                + 0.5 * weights.w3 * qd_.norm_squared()
        };
        let (fa, fb) = (objective(&a.zeta_desired), objective(&b.zeta_desired));
        prop_assert!((fa - fb).abs() < 1e-6 * (1.0 + fa.abs()), "objective full {fa} vs condensed {fb}");
        prop_assert!((a.zeta_desired - b.zeta_desired).amax() < 2e-3,
            "full {} vs condensed {}", a.zeta_desired, b.zeta_desired);
        prop_assert!((a.r - b.r).amax() < 2e-3);
        let qd_ = b.zeta_desired.fixed_rows::<4>(4).into_owned();
        let qp_ = b.zeta_desired.fixed_rows::<4>(0).into_owned();
        for j in 0..4 {
            prop_assert!(qd_[j].abs() <= weights.velocity_limit[j] + 1e-6);
            prop_assert!(qp_[j] >= limits[j].0.min(q[j]) - 1e-6 && qp_[j] <= limits[j].1.max(q[j]) + 1e-6);
        }
    }
}

/// Repeated solves with changing data (the in-place update path) keep giving the fresh
/// solver's answer.
#[test]
fn in_place_updates_match_a_fresh_solver() {
    let model = ReferenceModel::default();
    let chain = SpatialChain::new(TaskVector::zeros());
    let limits = chain.joint_limits();
    let mut reused = QpRegulation::new(&model, QpWeights::default(), DT).unwrap();
    for k in 0..20 {
        let t = k as f64 * 0.1;
        let q = JointVector::new(0.2 * t.sin(), 0.5 + 0.3 * t.cos(), 0.6, 0.4 + 0.1 * t);
        let xd = TaskVector::new(0.05 * t.cos(), -0.03, 0.04 * t.sin());
        let dt = if k % 2 == 0 { DT } else { 2.0 * DT };
        let jac = chain.jacobian(&q);
        let input = RegulationInput {
            q: &q,
            jacobian: &jac,
            x_dot_desired: &xd,
            joint_limits: &limits,
            dt,
        };
        let a = reused.solve(&model, &input);
        let mut fresh = QpRegulation::new(&model, QpWeights::default(), dt).unwrap();
        let b = fresh.solve(&model, &input);
        assert!((a.zeta_desired - b.zeta_desired).amax() < 1e-6, "step {k}");
        assert!((a.r - b.r).amax() < 1e-6);
    }
}

/// An infeasible-looking demand (far beyond the velocity limits) is met as far as the bounds
/// allow: the QP clips, never exceeds them, and reports a non-zero residual δ.
#[test]
fn velocity_bounds_hold_under_large_demand() {
    let model = ReferenceModel::default();
    let weights = QpWeights::default();
    let mut qp = QpRegulation::new(&model, weights, DT).unwrap();
    let chain = SpatialChain::new(TaskVector::zeros());
    let q = JointVector::new(0.0, 0.6, 0.6, 0.6);
    let jac = chain.jacobian(&q);
    let limits = chain.joint_limits();
    let xd = TaskVector::new(5.0, 5.0, -5.0);
    let input = RegulationInput {
        q: &q,
        jacobian: &jac,
        x_dot_desired: &xd,
        joint_limits: &limits,
        dt: DT,
    };
    let out = qp.solve(&model, &input);
    assert_ne!(out.status, RegulationStatus::QpFallback);
    let qd = out.zeta_desired.fixed_rows::<4>(4);
    assert!(qd.amax() <= 3.0 + 1e-6);
    assert!(out.task_residual.norm() > 1.0);
    let dls = DampedLeastSquares::default().solve(&model, &input);
    assert!(dls.zeta_desired.fixed_rows::<4>(4).amax() <= 3.0 + 1e-12);
}

#[test]
fn qp_rejects_bad_weights() {
    let model = ReferenceModel::default();
    for w in [
        QpWeights {
            w1: 0.0,
            ..QpWeights::default()
        },
        QpWeights {
            w2: -1.0,
            ..QpWeights::default()
        },
        QpWeights {
            w3: f64::NAN,
            ..QpWeights::default()
        },
    ] {
        assert!(QpRegulation::new(&model, w, DT).is_err());
    }
    assert!(QpRegulation::new(&model, QpWeights::default(), 0.0).is_err());
}

/// The pinv path's posture term (Eq. 23's w₂ term in J's null space) leaves the task
/// velocity of damped least squares as it was and draws a hyperextended distal joint back:
/// the index as Fig. 8's pose x left it, medial 0.86 rad and distal −0.26 rad (past its
/// −0.227 limit), asked to hold its fingertip still; and, inside the limits, asked to move.
#[test]
fn the_posture_term_moves_the_joints_but_not_the_fingertip() {
    let model = ReferenceModel::default();
    let chain = SpatialChain::new(TaskVector::zeros());
    let limits = chain.joint_limits();
    let solve = |q: &JointVector, xd: &TaskVector, k: f64| {
        let jac = chain.jacobian(q);
        let input = RegulationInput {
            q,
            jacobian: &jac,
            x_dot_desired: xd,
            joint_limits: &limits,
            dt: DT,
        };
        let out = DampedLeastSquares::default()
            .with_posture_gain(k)
            .unwrap()
            .solve(&model, &input);
        out.zeta_desired.fixed_rows::<4>(4).into_owned()
    };
    let hyperextended = JointVector::new(0.03, -0.11, 0.86, -0.26);
    let inside = JointVector::new(0.03, 0.3, 0.86, 0.1);
    for (q, xd) in [
        (hyperextended, TaskVector::zeros()),
        (inside, TaskVector::new(0.02, -0.01, 0.03)),
    ] {
        let jac = chain.jacobian(&q);
        let (plain, postured) = (solve(&q, &xd, 0.0), solve(&q, &xd, 1.0));
        let extra = postured - plain;
        assert!(
            (jac * extra).norm() < 1e-9,
            "the fingertip moves by {}",
            jac * extra
        );
        assert!(extra[3] > 0.05, "distal joint drawn up: {extra}");
        assert!(extra[2] < 0.0, "medial joint gives way: {extra}");
    }
    assert_eq!(
        DampedLeastSquares::default().posture_gain(),
        handsync_controller::DEFAULT_POSTURE_GAIN
    );
    assert!(
        DampedLeastSquares::default()
            .with_posture_gain(-1.0)
            .is_err()
    );
    assert!(
        DampedLeastSquares::default()
            .with_posture_gain(f64::NAN)
            .is_err()
    );
}
