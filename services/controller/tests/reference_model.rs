//! The reference model (Eq. 11) and its Lyapunov equation (Theorem 4).

use handsync_controller::{
    ControllerError, InputMatrix, JointVector, ReferenceModel, ReferenceModelParams, StateMatrix,
    joint_state, lyapunov_residual, solve_lyapunov,
};
use nalgebra::{Matrix2, SMatrix};
use proptest::prelude::*;

#[test]
fn default_model_lyapunov_residual_and_p_positive_definite() {
    let m = ReferenceModel::default();
    let res = lyapunov_residual(m.a_r(), m.q(), m.p());
    assert!(res < 1e-10, "residual {res}");
    let eig = m.p().symmetric_eigenvalues();
    assert!(eig.min() > 0.0, "P eigenvalues {eig}");
    assert!((m.p() - m.p().transpose()).amax() < 1e-14);
    // A_r Hurwitz: every eigenvalue's real part < 0.
    for ev in m.a_r().complex_eigenvalues().iter() {
        assert!(ev.re < 0.0, "eigenvalue {ev}");
    }
}

#[test]
fn regulation_signal_is_pd_target() {
    // r = −B_r† A_r ζ^d = q^d + K⁻¹ D q̇^d for the per-joint second-order model.
    let p = ReferenceModelParams::default();
    let m = ReferenceModel::second_order(&p).unwrap();
    let q = JointVector::new(0.1, -0.2, 0.3, 0.4);
    let qd = JointVector::new(1.0, 0.5, -0.5, 0.25);
    let r = m.regulation_signal(&joint_state(&q, &qd));
    for j in 0..4 {
        let w = p.natural_frequency[j];
        let expect = q[j] + 2.0 * p.damping_ratio[j] * w / (w * w) * qd[j];
        assert!((r[j] - expect).abs() < 1e-12);
    }
    // ζ^d with q̇^d = 0 is then an equilibrium of Eq. 11.
    let zd = joint_state(&q, &JointVector::zeros());
    let r0 = m.regulation_signal(&zd);
    assert!(m.derivative(&zd, &r0).amax() < 1e-12);
}

#[test]
fn reference_state_converges_to_constant_target() {
    let m = ReferenceModel::default();
    let target = joint_state(
        &JointVector::new(0.3, 0.6, 0.9, -0.1),
        &JointVector::zeros(),
    );
    let r = m.regulation_signal(&target);
    let mut zr = joint_state(&JointVector::zeros(), &JointVector::zeros());
    for _ in 0..2000 {
        m.integrate(&mut zr, &r, 1e-3);
    }
    assert!((zr - target).amax() < 1e-6);
}

#[test]
fn non_hurwitz_and_rank_deficient_models_are_rejected() {
    let mut a = StateMatrix::identity(); // unstable
    let b = InputMatrix::from_fn(|i, j| if i == j + 4 { 1.0 } else { 0.0 });
    assert!(matches!(
        ReferenceModel::from_matrices(a, b, StateMatrix::identity()),
        Err(ControllerError::Lyapunov(_))
    ));
    a = -StateMatrix::identity();
    let b0 = InputMatrix::zeros();
    assert!(ReferenceModel::from_matrices(a, b0, StateMatrix::identity()).is_err());
    let mut bad = ReferenceModelParams::default();
    bad.natural_frequency[2] = f64::NAN;
    assert!(ReferenceModel::second_order(&bad).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    /// P A + Aᵀ P = −Q solved for random Hurwitz A (shifted random matrices).
    #[test]
    fn lyapunov_solution_has_small_residual(vals in proptest::collection::vec(-1.0f64..1.0, 16)) {
        let mut a = SMatrix::<f64, 4, 4>::from_column_slice(&vals);
        // Shift by the spectral abscissa bound so that A is Hurwitz.
        let bound = a.iter().map(|v| v.abs()).sum::<f64>();
        a -= SMatrix::<f64, 4, 4>::identity() * (bound + 0.5);
        let q = SMatrix::<f64, 4, 4>::identity();
        let p = solve_lyapunov(&a, &q).unwrap();
        prop_assert!(lyapunov_residual(&a, &q, &p) < 1e-9 * (1.0 + p.amax()));
        prop_assert!(p.symmetric_eigenvalues().min() > 0.0);
    }
}

#[test]
fn known_2x2_solution() {
    // A = [[0, 1], [−k, −d]], Q = I: P = [[ (k² + k + d²)/(2kd), 1/(2k) ], [1/(2k), (1 + k)/(2kd)]].
    let (k, d) = (4.0, 3.0);
    let a = Matrix2::new(0.0, 1.0, -k, -d);
    let p = solve_lyapunov(&a, &Matrix2::identity()).unwrap();
    let expect = Matrix2::new(
        (k * k + k + d * d) / (2.0 * k * d),
        1.0 / (2.0 * k),
        1.0 / (2.0 * k),
        (1.0 + k) / (2.0 * k * d),
    );
    assert!((p - expect).amax() < 1e-12, "{p} vs {expect}");
}
