//! Eq. 23's posture term −w₂/2 ‖q'‖² ("penalizing non-uniform joint angles") as a secondary
//! task in the fingertip Jacobian's null space.
//!
//! A finger has n_j = 4 joints for a 3-D fingertip position, so for a full-rank J one joint
//! direction moves no fingertip: n with J n = 0. A pseudo-inverse IK never chooses along n,
//! so nothing brings back a finger that reached its target with a joint pressed against its
//! limit (Fig. 8's index did, its distal joint at −0.32 rad, when a replicate started from a
//! hand fallen under gravity; docs/notes/2026-12-18-fig8-start-and-posture.md).
//!
//! ```text
//! q̇_posture = −k N (q − q̄),   N = n nᵀ / (nᵀ n),   nₖ = (−1)ᵏ det J₋ₖ
//! ```
//! J₋ₖ is J without column k: the four signed 3 × 3 minors span the null space of a full-rank
//! 3 × 4 matrix (Laplace expansion of the 4 × 4 matrix [rᵢ; J], rᵢ a row of J, repeated: 0), so
//! N is the exact projector onto it, J q̇_posture = 0, and the task velocity J q̇' is unchanged.
//! q̄ is the middle of each joint's range (Liégeois' joint-limit avoidance; with the flexion
//! joints' ranges alike it also spreads the flexion evenly, the uniform configuration Eq. 23
//! favours); k (1/s) is the rate at which the distance from it shrinks along n. Near a
//! singularity (rank J < 3) every minor vanishes and the term switches itself off.

use crate::types::{FingerJacobian, JOINTS_PER_FINGER as NJ, JointLimits, JointVector};
use nalgebra::Matrix3;

/// ‖n‖ below this fraction of the minors' scale (the cube of J's mean column norm) counts as
/// singular: no null-space direction.
const SINGULAR: f64 = 1e-6;

/// n, J n = 0, from the signed 3 × 3 minors of J; `None` when J is (nearly) rank-deficient.
pub fn null_space_direction(j: &FingerJacobian) -> Option<JointVector> {
    let minor = |skip: usize| {
        let mut m = Matrix3::zeros();
        let mut c = 0;
        for k in 0..NJ {
            if k != skip {
                m.set_column(c, &j.column(k));
                c += 1;
            }
        }
        m.determinant()
    };
    let n = JointVector::from_fn(|k, _| if k % 2 == 0 { minor(k) } else { -minor(k) });
    let scale = (j.norm() / (NJ as f64).sqrt()).powi(3);
    (n.norm() > SINGULAR * scale && n.iter().all(|v| v.is_finite())).then_some(n)
}

/// q̄: the middle of each joint's range.
pub fn range_middle(limits: &JointLimits) -> JointVector {
    JointVector::from_fn(|k, _| 0.5 * (limits[k].0 + limits[k].1))
}

/// −k N (q − q̄): the joint velocity that draws q towards the middle of its range without
/// moving the fingertip (zero when J has no null space or k = 0).
pub fn posture_velocity(
    q: &JointVector,
    limits: &JointLimits,
    j: &FingerJacobian,
    gain: f64,
) -> JointVector {
    if gain == 0.0 {
        return JointVector::zeros();
    }
    let Some(n) = null_space_direction(j) else {
        return JointVector::zeros();
    };
    let d = q - range_middle(limits);
    n * (-gain * n.dot(&d) / n.norm_squared())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::FingerJacobian;

    fn jacobian() -> FingerJacobian {
        FingerJacobian::new(
            0.00, 0.05, 0.03, 0.01, //
            0.04, 0.00, 0.00, 0.00, //
            0.00, -0.02, 0.03, 0.02,
        )
    }

    const LIMITS: JointLimits = [
        (-0.47, 0.47),
        (-0.196, 1.61),
        (-0.174, 1.709),
        (-0.227, 1.618),
    ];

    #[test]
    fn the_direction_moves_no_fingertip() {
        let j = jacobian();
        let n = null_space_direction(&j).unwrap();
        assert!((j * n).norm() < 1e-12 * n.norm(), "J n = {}", j * n);
    }

    #[test]
    fn a_rank_deficient_jacobian_has_no_direction() {
        let mut j = jacobian();
        let c = j.column(1).into_owned();
        j.set_column(2, &(c * 2.0));
        j.set_column(3, &(c * -1.0));
        assert_eq!(null_space_direction(&j), None);
        assert_eq!(
            posture_velocity(&JointVector::zeros(), &LIMITS, &j, 1.0),
            JointVector::zeros()
        );
    }

    #[test]
    fn a_joint_past_its_limit_is_drawn_back_without_moving_the_fingertip() {
        let j = jacobian();
        let q = JointVector::new(0.0, 0.0, 0.76, -0.32);
        let v = posture_velocity(&q, &LIMITS, &j, 2.0);
        assert!((j * v).norm() < 1e-12, "fingertip velocity {}", j * v);
        let d = q - range_middle(&LIMITS);
        assert!(v.dot(&d) < 0.0, "shrinks the distance to q̄: {v}");
        // The rate: the component of q − q̄ along n shrinks at k.
        let n = null_space_direction(&j).unwrap().normalize();
        assert!((v.dot(&n) + 2.0 * d.dot(&n)).abs() < 1e-12);
        assert_eq!(posture_velocity(&q, &LIMITS, &j, 0.0), JointVector::zeros());
    }
}
