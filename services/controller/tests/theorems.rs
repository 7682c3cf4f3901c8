//! Property tests of Theorems 1–3 (Appendix A-B, A-C, A-D) and the identity Eq. 22, over
//! random inputs, integrating the DSs with explicit Euler at dt = 1 ms.

use handsync_controller::{
    AttractorPair, Coordination, CoupledDs, FingerRole, IntermediateDs, TaskSpaceDs, TaskVector,
    coupling_variable,
};
use nalgebra::{Matrix3, Rotation3};
use proptest::prelude::*;

const DT: f64 = 1e-3;

fn vec3() -> impl Strategy<Value = TaskVector> {
    (-0.1f64..0.1, -0.1f64..0.1, -0.1f64..0.1).prop_map(|(a, b, c)| TaskVector::new(a, b, c))
}

fn spd() -> impl Strategy<Value = Matrix3<f64>> {
    (
        (1.0f64..10.0, 1.0f64..10.0, 1.0f64..10.0),
        (-3.0f64..3.0, -3.0f64..3.0, -3.0f64..3.0),
    )
        .prop_map(|((a, b, c), (r, p, y))| {
            let rot = Rotation3::from_euler_angles(r, p, y).into_inner();
            rot * Matrix3::from_diagonal(&TaskVector::new(a, b, c)) * rot.transpose()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Theorem 1: Eq. 5 converges to z^d, with V = (z − z^d)²/2 non-increasing along the way.
    #[test]
    fn theorem1_intermediate_ds_converges(
        z0 in -2.0f64..3.0, zd in 0.0f64..1.0, b1 in 0.5f64..2.0, b2 in 1.0f64..10.0
    ) {
        let g = IntermediateDs::new(b1, b2).unwrap();
        let mut z = z0;
        let mut v = 0.5 * (z - zd) * (z - zd);
        for _ in 0..40_000 {
            z += g.velocity(z, zd) * DT;
            let v_new = 0.5 * (z - zd) * (z - zd);
            prop_assert!(v_new <= v + 1e-15);
            v = v_new;
        }
        prop_assert!((z - zd).abs() < 1e-4, "z = {z}, z^d = {zd}");
    }

    /// Theorem 2: Eq. 6 drives x to the moving target x* of Eq. 4 (z following Eq. 5) and so to
    /// x^d of Eq. 3; ‖x − x*‖_P decreases (here P = I, A_x symmetric).
    #[test]
    fn theorem2_task_space_ds_converges(
        x1 in vec3(), x2 in vec3(), x0 in vec3(), z0 in 0.0f64..1.0, zd in 0.0f64..1.0, a in spd()
    ) {
        prop_assume!((x2 - x1).norm() > 0.01);
        let g = IntermediateDs::default();
        let f = TaskSpaceDs::new(a).unwrap();
        let pair = AttractorPair::new(x1, x2).unwrap();
        let (mut x, mut z) = (x0, z0);
        let mut err = (x - pair.target_point(z)).norm();
        for k in 0..20_000 {
            let z_dot = g.velocity(z, zd);
            let x_dot = f.velocity(&pair, &x, z, z_dot);
            x += x_dot * DT;
            z += z_dot * DT;
            let e = (x - pair.target_point(z)).norm();
            // Continuous time: d/dt ‖e‖² = −2 eᵀ A_x e < 0; Euler adds O(dt²).
            if k > 0 {
                prop_assert!(e <= err * (1.0 + 1e-9) + 1e-12, "step {k}: {e} > {err}");
            }
            err = e;
        }
        prop_assert!(err < 1e-6);
        prop_assert!((x - pair.target_point(zd)).norm() < 1e-5);
    }

    /// Theorem 3: the coupled system (Eq. 9–10 with Algorithm 1's clamping), integrated with the
    /// ideal fingertip kinematics ẋᵢ = ẋᵢ^d from random starts, brings every αᵢ → z^d,
    /// z^c → z^d and ‖xᵢ − xᵢ^d‖ → 0.
    #[test]
    fn theorem3_coupled_system_converges(
        n in 2usize..=4,
        ends in proptest::collection::vec((vec3(), vec3(), vec3()), 4),
        zd in 0.0f64..1.0,
    ) {
        for (a, b, _) in &ends {
            prop_assume!((b - a).norm() > 0.01);
        }
        let mut pairs = [AttractorPair::new(TaskVector::zeros(), TaskVector::x()).unwrap(); 4];
        let mut x = [TaskVector::zeros(); 4];
        for i in 0..4 {
            pairs[i] = AttractorPair::new(ends[i].0, ends[i].1).unwrap();
            x[i] = ends[i].2;
        }
        let mut ds = CoupledDs::<4>::default();
        let mut roles = [FingerRole::Inactive; 4];
        roles[..n].fill(FingerRole::Coupled);
        ds.set_roles(roles);
        let mut out = Coordination::<4>::default();
        for _ in 0..30_000 {
            ds.step(&pairs, zd, &x, DT, &mut out);
            for (xi, f) in x.iter_mut().zip(&out.fingers).take(n) {
                *xi += f.x_dot_desired * DT;
            }
        }
        ds.step(&pairs, zd, &x, DT, &mut out);
        prop_assert!((out.z_coupling - zd).abs() < 1e-4);
        for i in 0..n {
            prop_assert!((out.fingers[i].alpha - zd).abs() < 1e-4, "alpha_{i} = {}", out.fingers[i].alpha);
            prop_assert!((x[i] - pairs[i].target_point(zd)).norm() < 1e-5);
        }
    }

    /// Eq. 22: Σ(z^d − zᵢ)² = Σ(z^c − zᵢ)² + (n_f + 2)(Σ(z^c − zᵢ))² with z^c of Eq. 10 taken at
    /// αᵢ = zᵢ (as Appendix A-D does).
    #[test]
    fn eq22_identity(zs in proptest::collection::vec(-1.0f64..2.0, 1..8), zd in 0.0f64..1.0) {
        let n = zs.len() as f64;
        let zc = coupling_variable(zd, &zs);
        let lhs: f64 = zs.iter().map(|z| (zd - z).powi(2)).sum();
        let s: f64 = zs.iter().map(|z| zc - z).sum();
        let rhs: f64 = zs.iter().map(|z| (zc - z).powi(2)).sum::<f64>() + (n + 2.0) * s * s;
        prop_assert!((lhs - rhs).abs() < 1e-12 * (1.0 + lhs));
    }
}

/// Theorem 3's "waiting" behaviour (Section IV-C3): a finger held still keeps the others near
/// it in α instead of letting them run to z^d.
#[test]
fn blocked_finger_makes_the_others_wait() {
    let pairs = [
        AttractorPair::new(TaskVector::new(0.0, 0.0, 0.1), TaskVector::zeros()).unwrap(),
        AttractorPair::new(
            TaskVector::new(0.0, 0.05, 0.1),
            TaskVector::new(0.0, 0.05, 0.0),
        )
        .unwrap(),
        AttractorPair::new(
            TaskVector::new(0.0, 0.1, 0.1),
            TaskVector::new(0.0, 0.1, 0.0),
        )
        .unwrap(),
    ];
    let mut x = [*pairs[0].start(), *pairs[1].start(), *pairs[2].start()];
    let ds = CoupledDs::<3>::default();
    let mut out = Coordination::<3>::default();
    for _ in 0..5_000 {
        ds.step(&pairs, 0.0, &x, DT, &mut out);
        // Finger 0 blocked.
        for (xi, f) in x.iter_mut().zip(&out.fingers).skip(1) {
            *xi += f.x_dot_desired * DT;
        }
    }
    ds.step(&pairs, 0.0, &x, DT, &mut out);
    // Alone, 5 s of Eq. 5 would bring α from 1 to ≈ 0; coupled, the others stay within the
    // equilibrium of Eq. 10 with α₀ = 1: α = z^c = (0 + 1 + 2α)/4 ⇒ α = 0.5.
    for i in 1..3 {
        assert!(
            (out.fingers[i].alpha - 0.5).abs() < 0.01,
            "alpha = {}",
            out.fingers[i].alpha
        );
    }
    // An independent finger does not wait.
    let mut ds_ind = CoupledDs::<3>::default();
    ds_ind.set_roles([
        FingerRole::Coupled,
        FingerRole::Independent,
        FingerRole::Coupled,
    ]);
    let mut x = [*pairs[0].start(), *pairs[1].start(), *pairs[2].start()];
    for _ in 0..10_000 {
        ds_ind.step(&pairs, 0.0, &x, DT, &mut out);
        for (xi, f) in x.iter_mut().zip(&out.fingers).skip(1) {
            *xi += f.x_dot_desired * DT;
        }
    }
    ds_ind.step(&pairs, 0.0, &x, DT, &mut out);
    assert!(out.fingers[1].alpha.abs() < 1e-3);
    // Coupled: finger 0 (α = 1) and 2: α₂ = (0 + 1 + α₂)/3 ⇒ α₂ = 0.5.
    assert!((out.fingers[2].alpha - 0.5).abs() < 0.01);
}
