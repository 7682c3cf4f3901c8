//! Fingertip position inverse kinematics for the teacher: damped least squares on the
//! finger's 3 × 4 translational Jacobian, joint limits enforced, warm-started from the last
//! solution (the teacher's fingers move a fraction of a millimetre per frame).

use handsync_hand::{Finger, HandModel};
use nalgebra::{Matrix3, SVector, Vector3};

/// Settings of [`solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSettings {
    /// Most damped-least-squares iterations per solve.
    pub max_iterations: usize,
    /// Stop below this residual (m).
    pub tolerance: f64,
    /// Damping λ² of (J Jᵀ + λ² I)⁻¹ (m²).
    pub damping: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tolerance: 1e-5,
            damping: 1e-4,
        }
    }
}

/// Moves `q` (the finger's 4 joints, starting guess) to put the fingertip site at `target`
/// (palm frame) within the joint limits; returns the remaining distance (m).
pub fn solve(
    hand: &HandModel,
    finger: Finger,
    target: &Vector3<f64>,
    q: &mut SVector<f64, 4>,
    s: &IkSettings,
) -> f64 {
    let limits = hand.joint_limits(finger);
    let mut residual = f64::INFINITY;
    for _ in 0..s.max_iterations {
        let (pose, j) = hand.fingertip_pose_and_jacobian(finger, q);
        let e = target - pose.translation.vector;
        residual = e.norm();
        if residual < s.tolerance {
            break;
        }
        let jjt = j * j.transpose() + Matrix3::identity() * s.damping;
        let Some(inv) = jjt.try_inverse() else {
            break;
        };
        *q += j.transpose() * (inv * e);
        for (k, (lo, hi)) in limits.iter().enumerate() {
            q[k] = q[k].clamp(*lo, *hi);
        }
    }
    residual
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reaches_a_reachable_point_and_reports_an_unreachable_one() {
        let hand = HandModel::allegro_left();
        let mut q = SVector::<f64, 4>::new(0.0, 0.3, 0.3, 0.3);
        let target = Vector3::new(0.065, 0.0, 0.072);
        let r = solve(
            &hand,
            Finger::Middle,
            &target,
            &mut q,
            &IkSettings::default(),
        );
        assert!(r < 1e-4, "residual {r}");
        let p = hand.fingertip_position(Finger::Middle, &q);
        assert!((p - target).norm() < 1e-4);
        let limits = hand.joint_limits(Finger::Middle);
        assert!((0..4).all(|k| q[k] >= limits[k].0 && q[k] <= limits[k].1));
        let far = Vector3::new(0.5, 0.0, 0.0);
        let r = solve(&hand, Finger::Middle, &far, &mut q, &IkSettings::default());
        assert!(r > 0.2, "residual {r}");
    }
}
