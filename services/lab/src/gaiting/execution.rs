//! Executing a plan learned from demonstration (Section VII-D2): the segments in the order
//! the demonstrations showed, each as task goals for the grasp service and the controller.
//!
//! * A segment in which the object turned (its mean rotation ‖ω‖·T, from its mean object
//!   twist and mean duration, at least [`MIN_ROLL_RAD`]) rolls the object: the goal's target
//!   orientation is that rotation about ω̂ from where the object is when the segment starts;
//!   the grasp service turns it into Eq. 17 attractors. Every finger in contact is coupled
//!   in the grasp: a finger the plan marks detached here slid along the object in the
//!   demonstrations (it moved relative to it, ℓ = 0, while supporting it), and a planar grasp
//!   of the two that stayed put would be undetermined. It ends when the object has turned by
//!   `angle_done_fraction` of that, or after `timeout_factor` × T.
//! * A segment with detached fingers (ℓ_i = 0) re-positions them: each moves, exempt from
//!   the coupling, to its attractor x_i⁽²⁾ (object frame, mapped to the hand frame through the
//!   object's pose now) in three moves — lift off the surface (away from the object's long
//!   axis), travel above the attractor,
//!   place it pressed in — while the contributing fingers hold, pressing towards the object
//!   (the goal names every finger with its role and attractor pair, which the controller
//!   runs directly; the grasp service leaves the detached fingers out of the grasp). A move
//!   ends when the fingertip is within `reach_m` of its target, or after `move_timeout_s`;
//!   the placing move also waits for the contact.
//!
//! The plan's segments and attractors are the segmenter's; nothing here knows the teacher.

use handsync_segmenter::{FingerRole, TaskPlan};
use nalgebra::{Isometry3, Point3, Unit, UnitQuaternion, Vector3};

use crate::error::LabError;

/// A segment whose mean rotation ‖ω‖·T is at least this rolls the object (rad; 2°).
pub const MIN_ROLL_RAD: f64 = 0.035;

/// Model order (index, middle, ring, thumb) of the segmenter's fingers (thumb, index, middle,
/// ring): `SEGMENTER_TO_MODEL[s]` is the model index of segmenter finger s.
const SEGMENTER_TO_MODEL: [usize; 4] = [3, 0, 1, 2];

/// Settings of the executor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExecutionSettings {
    /// Rolling tasks to run (each: one pass through the plan's order).
    pub tasks: usize,
    /// How far a detached finger lifts off the surface (m).
    pub lift_m: f64,
    /// How far a placed finger is asked into the surface (m), and how far holding fingers
    /// press.
    pub press_m: f64,
    /// A move is done within this of its target (m).
    pub reach_m: f64,
    /// A re-positioning move ends after this at the latest (s).
    pub move_timeout_s: f64,
    /// A rolling segment ends after this × its mean duration T (plus 1 s).
    pub timeout_factor: f64,
    /// A rolling segment is done once the object has turned this fraction of ‖ω‖·T.
    pub angle_done_fraction: f64,
}

impl Default for ExecutionSettings {
    fn default() -> Self {
        Self {
            tasks: 4,
            lift_m: 0.012,
            press_m: 0.003,
            reach_m: 0.004,
            move_timeout_s: 1.0,
            timeout_factor: 3.0,
            angle_done_fraction: 0.9,
        }
    }
}

/// What the executor asks for (hand frame, model finger order).
#[derive(Debug, Clone, PartialEq)]
pub struct GoalCommand {
    /// e.g. `task 1 segment 2 (index updating) lift`.
    pub name: String,
    /// ℓ per finger: true = contributing (coupled).
    pub contributing: [bool; 4],
    /// Attractor pairs (x⁽¹⁾, x⁽²⁾) per finger for a re-positioning move; `None` while rolling
    /// (the grasp service computes the attractors).
    pub attractors: Option<[(Vector3<f64>, Vector3<f64>); 4]>,
    /// The object's target orientation while rolling.
    pub target_orientation: Option<UnitQuaternion<f64>>,
}

/// What the executor sees at one instant (hand frame, model finger order).
#[derive(Debug, Clone, Copy)]
pub struct Observation {
    /// Simulated seconds.
    pub t: f64,
    /// The object's pose, hand frame.
    pub object: Isometry3<f64>,
    /// Fingertip positions (m), hand frame.
    pub fingertips: [Vector3<f64>; 4],
    /// Which fingertips touch the object.
    pub in_contact: [bool; 4],
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Move {
    Lift,
    Travel,
    Place,
}

/// One segment as executed.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentLog {
    /// Rolling task, from 0.
    pub task: usize,
    /// The segment's index in the plan's `segments`.
    pub segment: usize,
    /// Simulated time it started (s).
    pub start_t: f64,
    /// Simulated time it ended (s).
    pub end_t: f64,
    /// Ended by its condition (not by a timeout).
    pub completed: bool,
}

/// The state machine that runs a plan.
pub struct PlanExecutor {
    plan: TaskPlan,
    s: ExecutionSettings,
    /// Position in `plan.order`, rolling task.
    pos: usize,
    task: usize,
    seg_start: Option<(f64, Isometry3<f64>)>,
    task_start: Option<Isometry3<f64>>,
    moving: Option<(Move, f64, [Vector3<f64>; 4])>,
    /// Roll of each finished task about the plan's roll axis (rad).
    pub task_rolls: Vec<f64>,
    /// Every segment executed, in order.
    pub log: Vec<SegmentLog>,
    done: bool,
}

impl PlanExecutor {
    /// An executor of `plan`; an error if the plan has no order to run or nothing in it rolls
    /// the object.
    pub fn new(plan: TaskPlan, s: ExecutionSettings) -> Result<PlanExecutor, LabError> {
        if plan.order.is_empty() || plan.order.iter().any(|&k| k >= plan.segments.len()) {
            return Err(LabError::Invalid(
                "the plan has no segment order to execute".into(),
            ));
        }
        let e = PlanExecutor {
            plan,
            s,
            pos: 0,
            task: 0,
            seg_start: None,
            task_start: None,
            moving: None,
            task_rolls: Vec::new(),
            log: Vec::new(),
            done: false,
        };
        if !e.plan.order.iter().any(|&k| e.rolling(k).is_some()) {
            return Err(LabError::Invalid(
                "the plan has no segment in which the object turns (nothing rolls it)".into(),
            ));
        }
        Ok(e)
    }

    /// Whether every rolling task has run.
    pub fn finished(&self) -> bool {
        self.done
    }

    /// The plan's roll per task: Σ over the order's all-contributing segments of ‖ω‖·T (rad),
    /// and the axis of the first one.
    pub fn planned_roll(&self) -> (f64, Unit<Vector3<f64>>) {
        let mut total = 0.0;
        let mut axis = None;
        for &k in &self.plan.order {
            if let Some((w, angle)) = self.rolling(k) {
                total += angle;
                axis.get_or_insert(w);
            }
        }
        (total, axis.unwrap_or_else(Vector3::y_axis))
    }

    /// A rolling segment's axis and angle.
    fn rolling(&self, k: usize) -> Option<(Unit<Vector3<f64>>, f64)> {
        let seg = &self.plan.segments[k];
        let w = Vector3::new(
            seg.object_velocity[3],
            seg.object_velocity[4],
            seg.object_velocity[5],
        );
        let (axis, speed) = Unit::try_new_and_get(w, 1e-9)?;
        let angle = speed * seg.mean_duration_s;
        (angle >= MIN_ROLL_RAD).then_some((axis, angle))
    }

    fn contributing(&self, k: usize) -> [bool; 4] {
        let mut c = [true; 4];
        for (s, r) in self.plan.segments[k].roles.iter().enumerate() {
            c[SEGMENTER_TO_MODEL[s]] = *r == FingerRole::Contributing;
        }
        c
    }

    /// The detached fingers' attractors x⁽²⁾ in the hand frame at the object pose `object`.
    fn attractors(&self, k: usize, object: &Isometry3<f64>) -> [Option<Vector3<f64>>; 4] {
        let mut out = [None; 4];
        for (s, a) in self.plan.segments[k].attractors.iter().enumerate() {
            if let Some(p) = a {
                out[SEGMENTER_TO_MODEL[s]] = Some(
                    object
                        .transform_point(&Point3::from(Vector3::from(*p)))
                        .coords,
                );
            }
        }
        out
    }

    /// Roll of `now` relative to `from` about `axis` (rad).
    fn roll(from: &Isometry3<f64>, now: &Isometry3<f64>, axis: &Unit<Vector3<f64>>) -> f64 {
        (now.rotation * from.rotation.inverse())
            .scaled_axis()
            .dot(axis)
    }

    fn end_segment(&mut self, t: f64, completed: bool, o: &Observation) {
        let (start_t, _) = self.seg_start.take().unwrap_or((t, o.object));
        self.log.push(SegmentLog {
            task: self.task,
            segment: self.plan.order[self.pos],
            start_t,
            end_t: t,
            completed,
        });
        self.moving = None;
        self.pos += 1;
        if self.pos == self.plan.order.len() {
            let (_, axis) = self.planned_roll();
            let start = self.task_start.take().unwrap_or(o.object);
            self.task_rolls.push(Self::roll(&start, &o.object, &axis));
            self.pos = 0;
            self.task += 1;
            if self.task >= self.s.tasks {
                self.done = true;
            }
        }
    }

    /// Advances on an observation; returns the goal to publish when it changes.
    pub fn step(&mut self, o: &Observation) -> Option<GoalCommand> {
        if self.done {
            return None;
        }
        let k = self.plan.order[self.pos];
        self.task_start.get_or_insert(o.object);
        let (t0, pose0) = match self.seg_start {
            Some(s) => s,
            None => {
                self.seg_start = Some((o.t, o.object));
                return Some(self.begin(k, o));
            }
        };
        let seg = &self.plan.segments[k];
        let timeout = self.s.timeout_factor * seg.mean_duration_s + 1.0;
        if let Some((axis, angle)) = self.rolling(k) {
            let turned = Self::roll(&pose0, &o.object, &axis);
            let reached = turned >= self.s.angle_done_fraction * angle;
            if reached || o.t - t0 > timeout {
                self.end_segment(o.t, reached, o);
                return self.step(o);
            }
            return None;
        }
        // Re-positioning (a segment with nobody to re-position ends at once).
        let contributing = self.contributing(k);
        if contributing.iter().all(|c| *c) {
            self.end_segment(o.t, true, o);
            return self.step(o);
        }
        let (mv, since, targets) = self.moving?;
        let reached = (0..4)
            .filter(|&i| !contributing[i])
            .all(|i| (o.fingertips[i] - targets[i]).norm() <= self.s.reach_m);
        let touching = (0..4)
            .filter(|&i| !contributing[i])
            .all(|i| o.in_contact[i]);
        let timed_out = o.t - since > self.s.move_timeout_s;
        let next = match mv {
            Move::Lift if reached || timed_out => Some(Move::Travel),
            Move::Travel if reached || timed_out => Some(Move::Place),
            Move::Place if (touching && o.t - since > 0.1) || timed_out => None,
            _ => return None,
        };
        match next {
            Some(m) => Some(self.move_command(k, m, o)),
            None => {
                self.end_segment(o.t, touching, o);
                self.step(o)
            }
        }
    }

    fn begin(&mut self, k: usize, o: &Observation) -> GoalCommand {
        if let Some((axis, angle)) = self.rolling(k) {
            self.moving = None;
            return GoalCommand {
                name: format!("task {} segment {k} rolling", self.task + 1),
                contributing: [true; 4],
                attractors: None,
                target_orientation: Some(
                    UnitQuaternion::from_axis_angle(&axis, angle) * o.object.rotation,
                ),
            };
        }
        self.move_command(k, Move::Lift, o)
    }

    fn move_command(&mut self, k: usize, mv: Move, o: &Observation) -> GoalCommand {
        let contributing = self.contributing(k);
        let centre = o.object.translation.vector;
        // Away from the object: perpendicular to its long axis (its z), through its centre.
        let long = o.object.rotation * Vector3::z();
        let outward = |p: Vector3<f64>| {
            let d = p - centre;
            (d - long * d.dot(&long))
                .try_normalize(1e-9)
                .unwrap_or_else(Vector3::x)
        };
        let attract = self.attractors(k, &o.object);
        let targets: [Vector3<f64>; 4] = std::array::from_fn(|i| {
            let tip = o.fingertips[i];
            if contributing[i] {
                return tip - outward(tip) * self.s.press_m;
            }
            let goal = attract[i].unwrap_or(tip);
            match mv {
                Move::Lift => tip + outward(tip) * self.s.lift_m,
                Move::Travel => goal + outward(goal) * self.s.lift_m,
                Move::Place => goal - outward(goal) * self.s.press_m,
            }
        });
        let pairs = std::array::from_fn(|i| (o.fingertips[i], targets[i]));
        self.moving = Some((mv, o.t, targets));
        GoalCommand {
            name: format!(
                "task {} segment {k} re-positioning: {}",
                self.task + 1,
                match mv {
                    Move::Lift => "lift",
                    Move::Travel => "travel",
                    Move::Place => "place",
                }
            ),
            contributing,
            attractors: Some(pairs),
            target_orientation: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handsync_segmenter::{PlanSegment, PlanSettings};

    fn segment(state: usize, roles: [FingerRole; 4], w: f64) -> PlanSegment {
        PlanSegment {
            state,
            steps: 10,
            runs: 1,
            mean_duration_s: 1.0,
            roles,
            mean_squared_velocity: [0.0; 4],
            attractors: roles.map(|r| (r == FingerRole::Detached).then_some([0.0, -0.037, 0.0])),
            mean_positions: [[0.0; 3]; 4],
            mean_pressures: [0.0; 4],
            object_velocity: [0.0, 0.0, 0.0, 0.0, w, 0.0],
        }
    }

    fn plan() -> TaskPlan {
        use FingerRole::{Contributing as C, Detached as D};
        TaskPlan {
            format_version: 1,
            fingers: ["thumb", "index", "middle", "ring"].map(String::from),
            segments: vec![segment(0, [C, C, C, C], 0.3), segment(1, [D, C, C, C], 0.0)],
            order: vec![0, 1],
            runs: vec![],
            demonstrations: vec![],
            settings: PlanSettings::default(),
        }
    }

    fn at(t: f64, roll: f64, thumb: Vector3<f64>, touching: bool) -> Observation {
        Observation {
            t,
            object: Isometry3::from_parts(
                Vector3::new(0.055, 0.0, 0.035).into(),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), roll)
                    * UnitQuaternion::from_axis_angle(
                        &Vector3::x_axis(),
                        std::f64::consts::FRAC_PI_2,
                    ),
            ),
            fingertips: [
                Vector3::new(0.065, -0.03, 0.072),
                Vector3::new(0.065, 0.0, 0.072),
                Vector3::new(0.065, 0.03, 0.072),
                thumb,
            ],
            in_contact: [true, true, true, touching],
        }
    }

    #[test]
    fn rolls_then_repositions_the_thumb_through_lift_travel_place() {
        let mut e = PlanExecutor::new(
            plan(),
            ExecutionSettings {
                tasks: 1,
                ..Default::default()
            },
        )
        .unwrap();
        let thumb = Vector3::new(0.065, -0.02, -0.002);
        let start = at(0.0, 0.0, thumb, true);
        let g = e.step(&start).expect("rolling goal");
        assert!(g.attractors.is_none());
        let target = g.target_orientation.expect("a target orientation");
        let turn = target * start.object.rotation.inverse();
        assert!((turn.angle() - 0.3).abs() < 1e-9, "‖ω‖·T = 0.3 rad");
        assert!(
            e.step(&at(0.5, 0.1, thumb, true)).is_none(),
            "still rolling"
        );
        let lift = e.step(&at(1.0, 0.28, thumb, true)).expect("thumb lifts");
        assert_eq!(lift.contributing, [true, true, true, false]);
        let (from, to) = lift.attractors.unwrap()[3];
        assert!((from - thumb).norm() < 1e-12);
        assert!((to - thumb).norm() > 0.011, "lifted by lift_m");
        let travel = e.step(&at(1.2, 0.28, to, false)).expect("travel");
        let above = travel.attractors.unwrap()[3].1;
        let place = e.step(&at(1.5, 0.28, above, false)).expect("place");
        let down = place.attractors.unwrap()[3].1;
        assert!(
            e.step(&at(1.55, 0.28, down, true)).is_none(),
            "waits 0.1 s in contact"
        );
        assert!(e.step(&at(1.7, 0.28, down, true)).is_none());
        assert!(e.finished());
        assert_eq!(e.log.len(), 2);
        assert!(e.log.iter().all(|l| l.completed));
        assert!((e.task_rolls[0] - 0.28).abs() < 1e-9);
    }

    #[test]
    fn a_plan_that_rolls_nothing_is_refused() {
        let mut p = plan();
        p.order = vec![1];
        assert!(PlanExecutor::new(p, ExecutionSettings::default()).is_err());
    }
}
