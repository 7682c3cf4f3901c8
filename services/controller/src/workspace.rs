//! A gross reachability check of a plan's attractors: per finger, the axis-aligned box around
//! every fingertip position its joint limits allow (forward kinematics over a grid of in-limit
//! joint configurations), padded by a margin. An attractor outside it is no place that finger
//! can go: a plan in another frame or unit, or one computed for another hand. The box is
//! conservative (it holds unreachable corners too): it rejects the gross errors, not every
//! unreachable point. Grasp attractors x⁽²⁾ lie inside the object by the Eq. 16 offset
//! K_x⁻¹ Gᵢ λᵢ (centimetres), so the margin must leave room for it.

use crate::control_loop::samples::PlanInput;
use crate::coordination::coupled_ds::FingerRole;
use crate::kinematics::FingerKinematics;
use crate::types::{FINGERS, JointVector, TaskVector};

/// Default padding of each finger's box, m.
pub const WORKSPACE_MARGIN: f64 = 0.03;

/// Joint-grid levels per joint when sampling a finger's reach.
const LEVELS: usize = 7;

/// The box one fingertip can reach, padded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerWorkspace {
    /// Lower corner, palm frame, m.
    pub min: TaskVector,
    /// Upper corner, palm frame, m.
    pub max: TaskVector,
}

impl FingerWorkspace {
    /// The box around x(q) for q on a grid over the joint limits, padded by `margin` (m).
    pub fn of(kinematics: &impl FingerKinematics, margin: f64) -> Self {
        let limits = kinematics.joint_limits();
        let level = |j: usize, k: usize| {
            let (lo, hi) = limits[j];
            lo + (hi - lo) * k as f64 / (LEVELS - 1) as f64
        };
        let mut min = TaskVector::repeat(f64::INFINITY);
        let mut max = TaskVector::repeat(f64::NEG_INFINITY);
        for n in 0..LEVELS.pow(4) {
            let q = JointVector::from_fn(|j, _| level(j, n / LEVELS.pow(j as u32) % LEVELS));
            let x = kinematics.position(&q);
            min = min.inf(&x);
            max = max.sup(&x);
        }
        let pad = TaskVector::repeat(margin);
        FingerWorkspace {
            min: min - pad,
            max: max + pad,
        }
    }

    /// Whether `x` lies in the box.
    pub fn contains(&self, x: &[f64; 3]) -> bool {
        (0..3).all(|k| x[k] >= self.min[k] && x[k] <= self.max[k])
    }
}

/// The four fingers' boxes (ff, mf, rf, th).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandWorkspace(pub [FingerWorkspace; FINGERS]);

impl HandWorkspace {
    /// Each finger's box, padded by `margin` (m).
    pub fn of<K: FingerKinematics>(fingers: &[K; FINGERS], margin: f64) -> Self {
        HandWorkspace(std::array::from_fn(|i| {
            FingerWorkspace::of(&fingers[i], margin)
        }))
    }

    /// `Ok` when every attractor of every finger the plan uses (not [`FingerRole::Inactive`])
    /// lies in that finger's box; else which one does not, and where.
    pub fn check(&self, plan: &PlanInput) -> Result<(), String> {
        const NAMES: [&str; FINGERS] = ["index", "middle", "ring", "thumb"];
        for (i, role) in plan.roles.iter().enumerate() {
            if *role == FingerRole::Inactive {
                continue;
            }
            let w = &self.0[i];
            for (m, step) in plan.waypoints[..plan.count].iter().enumerate() {
                let x = step[i];
                if !w.contains(&x) {
                    return Err(format!(
                        "the {} finger's attractor {m} ({:.3}, {:.3}, {:.3}) m lies outside its \
                         workspace (palm frame x {:.3}…{:.3}, y {:.3}…{:.3}, z {:.3}…{:.3} m): \
                         another frame or unit?",
                        NAMES[i],
                        x[0],
                        x[1],
                        x[2],
                        w.min[0],
                        w.max[0],
                        w.min[1],
                        w.max[1],
                        w.min[2],
                        w.max[2],
                    ));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::HandFinger;
    use handsync_hand::HandModel;
    use std::sync::Arc;

    fn hand() -> [HandFinger; FINGERS] {
        HandFinger::all(Arc::new(HandModel::allegro_left()))
    }

    #[test]
    fn every_in_limit_fingertip_is_inside_and_far_points_are_not() {
        let fingers = hand();
        let ws = HandWorkspace::of(&fingers, 0.0);
        // Configurations off the sampling grid: pseudo-random in-limit q.
        let mut s = 0x2545_f491_u64;
        for (i, f) in fingers.iter().enumerate() {
            let limits = f.joint_limits();
            // The grid's box may cut a curved edge by a hair between grid points.
            let padded = FingerWorkspace::of(f, 0.005);
            for _ in 0..500 {
                let q = JointVector::from_fn(|j, _| {
                    s = s
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    let u = (s >> 11) as f64 / (1u64 << 53) as f64;
                    limits[j].0 + (limits[j].1 - limits[j].0) * u
                });
                let x = f.position(&q);
                assert!(padded.contains(&[x[0], x[1], x[2]]), "finger {i} at {x:?}");
            }
            assert!(!ws.0[i].contains(&[1.0, 0.0, 0.0]));
            assert!(!ws.0[i].contains(&[0.0, 0.0, -0.5]));
        }
    }

    #[test]
    fn a_plan_a_metre_away_is_refused_with_the_finger_and_point() {
        let fingers = hand();
        let ws = HandWorkspace::of(&fingers, WORKSPACE_MARGIN);
        let q = JointVector::new(0.0, 0.4, 0.4, 0.3);
        let tips: [[f64; 3]; FINGERS] = std::array::from_fn(|i| {
            let x = fingers[i].position(&q);
            [x[0], x[1], x[2]]
        });
        let good = PlanInput::new(1, &[tips, tips], [FingerRole::Coupled; FINGERS], 0.0).unwrap();
        assert_eq!(ws.check(&good), Ok(()));
        let mut far = tips;
        far[1] = [1.0, 0.0, 0.0];
        let bad = PlanInput::new(2, &[tips, far], [FingerRole::Coupled; FINGERS], 0.0).unwrap();
        let why = ws.check(&bad).unwrap_err();
        assert!(
            why.contains("middle") && why.contains("(1.000, 0.000, 0.000)"),
            "{why}"
        );
        // The same point for a finger the plan leaves out is no reason to refuse it.
        let mut roles = [FingerRole::Coupled; FINGERS];
        roles[1] = FingerRole::Inactive;
        let ignored = PlanInput::new(3, &[tips, far], roles, 0.0).unwrap();
        assert_eq!(ws.check(&ignored), Ok(()));
    }
}
