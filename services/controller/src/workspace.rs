//! A gross reachability check of a plan's attractors: per finger, the axis-aligned box around
//! every fingertip position its joint limits allow (forward kinematics over a grid of in-limit
//! joint configurations), padded by a margin. An attractor outside it is no place that finger
//! can go: a plan in another frame or unit, or one computed for another hand. The box is
//! conservative (it holds unreachable corners too): it rejects the gross errors, not every
//! unreachable point. Grasp attractors x⁽²⁾ lie inside the object by the Eq. 16 offset
//! K_x⁻¹ Gᵢ λᵢ (centimetres), so the margin must leave room for it.
//!
//! Eq. 17's attractors lead the contacts by Gᵢᵀ ζ̇_o^d δ, which for an in-hand translation is
//! the object's whole remaining displacement times k δ (the lab's k = 2/s, δ = 3 s: 12 cm for
//! 20 mm): a finger pushing the object may be sent beyond its reach on purpose. An attractor at
//! most [`WORKSPACE_CLAMP`] outside its finger's box is therefore projected onto the box (the
//! finger still pushes the same way, to where it can go); only one farther out refuses the plan.

use crate::control_loop::samples::PlanInput;
use crate::coordination::coupled_ds::FingerRole;
use crate::kinematics::FingerKinematics;
use crate::types::{FINGERS, JointVector, TaskVector};

/// Default padding of each finger's box, m.
pub const WORKSPACE_MARGIN: f64 = 0.03;

/// Default distance beyond a finger's padded box within which an attractor is projected onto
/// the box rather than refused, m (`--workspace-clamp`): more than the reach an Eq. 17 lead
/// asks beyond the box, far less than a plan in millimetres or in the world frame is off.
pub const WORKSPACE_CLAMP: f64 = 0.10;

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

    /// The point of the box nearest to `x` (`x` itself when inside).
    pub fn nearest(&self, x: &[f64; 3]) -> [f64; 3] {
        std::array::from_fn(|k| x[k].clamp(self.min[k], self.max[k]))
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

    /// Fits `plan` into the boxes: every attractor of every finger the plan uses (not
    /// [`FingerRole::Inactive`]) inside its finger's box stays, one at most `clamp` (m) outside
    /// is moved to the nearest point of the box; returns how many were moved. Err, the plan
    /// untouched, when one lies farther out: which finger, which point, which box.
    pub fn fit(&self, plan: &mut PlanInput, clamp: f64) -> Result<usize, String> {
        const NAMES: [&str; FINGERS] = ["index", "middle", "ring", "thumb"];
        let mut fitted = *plan;
        let mut moved = 0;
        for (i, role) in plan.roles.iter().enumerate() {
            if *role == FingerRole::Inactive {
                continue;
            }
            let w = &self.0[i];
            for (m, step) in fitted.waypoints[..plan.count].iter_mut().enumerate() {
                let x = step[i];
                let near = w.nearest(&x);
                let off = (0..3).map(|k| (x[k] - near[k]).powi(2)).sum::<f64>().sqrt();
                if off > clamp {
                    return Err(format!(
                        "the {} finger's attractor {m} ({:.3}, {:.3}, {:.3}) m lies {off:.3} m \
                         outside its workspace (palm frame x {:.3}…{:.3}, y {:.3}…{:.3}, z \
                         {:.3}…{:.3} m; up to {clamp:.3} m is projected): another frame or unit?",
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
                if off > 0.0 {
                    step[i] = near;
                    moved += 1;
                }
            }
        }
        *plan = fitted;
        Ok(moved)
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

    /// The default boxes and the fingertips of every finger at one in-limit pose.
    fn workspace_and_fingertips() -> (HandWorkspace, [[f64; 3]; FINGERS]) {
        let fingers = hand();
        let q = JointVector::new(0.0, 0.4, 0.4, 0.3);
        let tips = std::array::from_fn(|i| {
            let x = fingers[i].position(&q);
            [x[0], x[1], x[2]]
        });
        (HandWorkspace::of(&fingers, WORKSPACE_MARGIN), tips)
    }

    #[test]
    fn a_plan_a_metre_away_is_refused_with_the_finger_and_point() {
        let (ws, tips) = workspace_and_fingertips();
        let mut good =
            PlanInput::new(1, &[tips, tips], [FingerRole::Coupled; FINGERS], 0.0).unwrap();
        let before = good;
        assert_eq!(ws.fit(&mut good, WORKSPACE_CLAMP), Ok(0));
        assert_eq!(good, before);
        let mut far = tips;
        far[1] = [1.0, 0.0, 0.0];
        let mut bad = PlanInput::new(2, &[tips, far], [FingerRole::Coupled; FINGERS], 0.0).unwrap();
        let before = bad;
        let why = ws.fit(&mut bad, WORKSPACE_CLAMP).unwrap_err();
        assert!(
            why.contains("middle") && why.contains("(1.000, 0.000, 0.000)"),
            "{why}"
        );
        assert_eq!(bad, before, "a refused plan is left as it came");
        // The same point for a finger the plan leaves out is no reason to refuse it.
        let mut roles = [FingerRole::Coupled; FINGERS];
        roles[1] = FingerRole::Inactive;
        let mut ignored = PlanInput::new(3, &[tips, far], roles, 0.0).unwrap();
        assert_eq!(ws.fit(&mut ignored, WORKSPACE_CLAMP), Ok(0));
    }

    #[test]
    fn an_eq17_lead_past_the_box_is_projected_onto_it() {
        let (ws, tips) = workspace_and_fingertips();
        // Every attractor 12 cm along the palm's y (the lab's 20 mm translation, k δ = 6).
        let lead: [[f64; 3]; FINGERS] = tips.map(|x| [x[0], x[1] + 0.12, x[2]]);
        let mut plan =
            PlanInput::new(1, &[tips, lead], [FingerRole::Coupled; FINGERS], 0.0).unwrap();
        let moved = ws.fit(&mut plan, WORKSPACE_CLAMP).unwrap();
        assert!(moved >= 1, "some lead leaves its box");
        for i in 0..FINGERS {
            let x = plan.waypoints[1][i];
            assert!(ws.0[i].contains(&x), "finger {i} at {x:?}");
            assert_eq!(plan.waypoints[0][i], tips[i], "x⁽¹⁾ inside stays");
            // Projected along y only: still ahead of the fingertip, never behind it.
            assert_eq!([x[0], x[2]], [lead[i][0], lead[i][2]]);
            assert!(x[1] > tips[i][1], "finger {i}: {} ≤ {}", x[1], tips[i][1]);
        }
        // With no clamp the same plan is refused.
        let mut strict =
            PlanInput::new(2, &[tips, lead], [FingerRole::Coupled; FINGERS], 0.0).unwrap();
        assert!(ws.fit(&mut strict, 0.0).is_err());
    }
}
