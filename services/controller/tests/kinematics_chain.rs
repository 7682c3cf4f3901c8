//! The synthetic test chain's Jacobian matches finite differences of its position.

mod common;

use common::chain::SpatialChain;
use handsync_controller::{FingerKinematics, JointVector, TaskVector};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn jacobian_matches_finite_differences(
        q0 in -0.47f64..0.47, q1 in -0.19f64..1.6, q2 in -0.17f64..1.7, q3 in -0.2f64..1.6
    ) {
        let k = SpatialChain::new(TaskVector::new(0.01, 0.02, -0.03));
        let q = JointVector::new(q0, q1, q2, q3);
        let j = k.jacobian(&q);
        let h = 1e-6;
        for c in 0..4 {
            let mut qp = q;
            let mut qm = q;
            qp[c] += h;
            qm[c] -= h;
            let fd = (k.position(&qp) - k.position(&qm)) / (2.0 * h);
            prop_assert!((fd - j.column(c)).norm() < 1e-8, "column {c}: {fd} vs {}", j.column(c));
        }
    }
}
