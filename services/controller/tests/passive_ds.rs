//! The Passive-DS baseline (Kronander & Billard 2016): D = Q Λ Qᵀ with e₁ along f.

mod common;

use common::chain::SpatialChain;
use handsync_controller::{
    FingerController, FingerInput, FingerKinematics, JointVector, PassiveDs, PassiveDsFinger,
    PassiveDsParams, TaskVector, damping_basis,
};
use proptest::prelude::*;

fn vec3() -> impl Strategy<Value = TaskVector> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(a, b, c)| TaskVector::new(a, b, c))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn damping_matrix_structure(f in vec3(), l1 in 1.0f64..50.0, l2 in 1.0f64..50.0, l3 in 1.0f64..50.0) {
        prop_assume!(f.norm() > 1e-3);
        let q = damping_basis(&f, &TaskVector::x());
        // Orthonormal, right-handed, first column along f.
        prop_assert!((q.transpose() * q - nalgebra::Matrix3::identity()).amax() < 1e-12);
        prop_assert!((q.determinant() - 1.0).abs() < 1e-12);
        prop_assert!((q.column(0) - f.normalize()).amax() < 1e-12);
        let mut law = PassiveDs::new(PassiveDsParams { lambda1: l1, lambda_perp: [l2, l3] }).unwrap();
        let d = law.damping_matrix(&f);
        prop_assert!((d - d.transpose()).amax() < 1e-12);
        // f is an eigenvector with eigenvalue λ₁.
        prop_assert!((d * f - f * l1).amax() < 1e-10 * (1.0 + l1));
        // The force opposes the velocity error: u·(ẋ − f) = −(ẋ − f)ᵀ D (ẋ − f) < 0.
        let xdot = f * 0.3 + TaskVector::new(0.1, -0.2, 0.05);
        let u = law.force(&xdot, &f);
        prop_assert!(u.dot(&(xdot - f)) < 0.0);
        prop_assert!((u + d * (xdot - f)).amax() < 1e-12);
    }
}

#[test]
fn torque_is_jacobian_transpose_of_force() {
    let chain = SpatialChain::new(TaskVector::zeros());
    let q = JointVector::new(0.1, 0.5, 0.4, 0.3);
    let qd = JointVector::new(0.2, -0.1, 0.3, 0.0);
    let jac = chain.jacobian(&q);
    let x = chain.position(&q);
    let xdd = TaskVector::new(0.02, 0.0, -0.01);
    let limits = chain.joint_limits();
    let params = PassiveDsParams::default();
    let mut finger = PassiveDsFinger::new(params).unwrap();
    finger.start(&q, &qd);
    let tau = finger.torque(&FingerInput {
        q: &q,
        qd: &qd,
        x: &x,
        jacobian: &jac,
        x_dot_desired: &xdd,
        joint_limits: &limits,
        torque_limit: &JointVector::repeat(0.7),
        dt: 1e-3,
    });
    let mut law = PassiveDs::new(params).unwrap();
    let u = law.force(&(jac * qd), &xdd);
    assert!((tau - jac.transpose() * u).amax() < 1e-14);
    assert!(finger.wants_gravity_compensation());
}

#[test]
fn zero_desired_velocity_keeps_last_axis() {
    let mut law = PassiveDs::new(PassiveDsParams {
        lambda1: 30.0,
        lambda_perp: [5.0, 5.0],
    })
    .unwrap();
    let f = TaskVector::new(0.0, 0.0, 0.1);
    let _ = law.damping_matrix(&f);
    let d0 = law.damping_matrix(&TaskVector::zeros());
    assert!((d0 * TaskVector::z() - TaskVector::z() * 30.0).amax() < 1e-12);
    assert!(
        PassiveDs::new(PassiveDsParams {
            lambda1: -1.0,
            lambda_perp: [1.0, 1.0]
        })
        .is_err()
    );
}
