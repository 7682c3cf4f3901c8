//! Executing a plan learned from demonstration (Section VII-D2): the segments in the order
//! the demonstrations showed, each as task goals for the grasp service and the controller.
//!
//! * **Placement**, once before the first task: a finger further than `place_tolerance_m`
//!   from where the plan's first rolling segment has it (its mean position about the object's
//!   centre, in the palm's axes) is re-positioned there, one finger at a time (not the thumb,
//!   by default; the thumb last where it is allowed).
//!   The controller's built-in approach closes the fingers on the object wherever they meet
//!   it; the demonstrations rolled it from a particular placement.
//! * A segment in which the object turned (its mean rotation ‖ω‖·T, from its mean object
//!   twist and mean duration, at least [`MIN_ROLL_RAD`]) rolls the object: the goal's target
//!   orientation is that rotation about ω̂ from where the object is when the segment starts;
//!   the grasp service turns it into Eq. 17 attractors for the contributing fingers (ℓ = 1;
//!   a thumb–index pinch is planned in the plane normal to ω̂). A finger with ℓ = 0 here slid
//!   along the object in the demonstrations: it stays where it is in the hand, on the face as
//!   the face turns under it (its goal follows the face every [`SLIDE_UPDATE_S`]). It ends
//!   when the object has turned by `angle_done_fraction` of ‖ω‖·T, or after
//!   `timeout_factor` × T.
//! * A segment with detached fingers (ℓ_i = 0) re-positions them one at a time, the thumb
//!   last (the others hold the object meanwhile), each to its attractor x_i⁽²⁾ in the frame
//!   the plan chose for it ([`AttractorFrame`]: the object's, or the palm's axes about the
//!   object's centre): lift off the face under the fingertip, travel above the face point
//!   nearest x⁽²⁾, place (a guarded move into the face that ends on contact; without contact,
//!   once more straight into the face under the fingertip); a finger already
//!   within the tolerance of its x⁽²⁾ stays. The contributing fingers hold, pressing
//!   `press_m` into their faces (the goal names every finger with its role and attractor
//!   pair, which the controller runs directly; the grasp service leaves the detached fingers
//!   out of the grasp). A move ends when the fingertip is within `reach_m` of its target, or
//!   after `move_timeout_s`.
//! * **Stance**: when a finger's lift would leave the object resting on contacts of its lower
//!   faces alone (gravity pressing it onto them, no finger opposing them: the thumb's, in the
//!   cuboid's rolling), and its centre, seen along `gravity`, lies less than `stance_margin_m`
//!   inside their support polygon ([`stance_margin`]), one of those fingers is first moved
//!   on its face to where the margin holds, with up to 3 mm more where the face allows, by as
//!   little as will do (its lateral place in the hand kept within [`STANCE_LATERAL_M`]). Off
//!   by default (`stance_margin_m` 0).
//!
//! The faces come from the object's known shape (`shape`, as the paper's contact frames did
//! here, Section VII-D3). The plan's segments and attractors are the segmenter's; nothing here
//! knows the teacher.

use handsync_grasp::ObjectShape;
use handsync_segmenter::{AttractorFrame, FingerRole, TaskPlan};
use nalgebra::{Isometry3, Point3, Unit, UnitQuaternion, Vector3};

use crate::error::LabError;
use crate::gaiting::SEGMENTER_FINGERS;
use crate::gaiting::stance::stance_margin;

/// A segment whose mean rotation ‖ω‖·T is at least this rolls the object (rad; 2°).
pub const MIN_ROLL_RAD: f64 = 0.035;

/// A finger moved for the stance keeps its place across the hand (the palm's y, along which
/// the fingers sit side by side) within this (m).
pub const STANCE_LATERAL_M: f64 = 0.005;

/// A finger moved for the stance is placed at least this far inside its face's edges (m).
const STANCE_EDGE_M: f64 = 0.008;

/// The grid on which stance places are searched (m).
const STANCE_GRID_M: f64 = 0.001;

/// Margin sought beyond [`ExecutionSettings::stance_margin_m`] where the face allows (m).
const STANCE_SLACK_M: f64 = 0.003;

/// Roll of `now` relative to `from` about `axis` (rad): the rotation vector of
/// q_now q_from⁻¹ projected on the axis.
pub fn roll_about(from: &Isometry3<f64>, now: &Isometry3<f64>, axis: &Unit<Vector3<f64>>) -> f64 {
    (now.rotation * from.rotation.inverse())
        .scaled_axis()
        .dot(axis)
}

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
    /// Before the first task, a finger further than this from where the plan's first rolling
    /// segment has it (its mean object-frame position) is placed there (m).
    pub place_tolerance_m: f64,
    /// Which fingers (model order) the placement may move. Default: not the thumb, the one
    /// finger opposing the others: lifting it before the first roll left the cuboid on three
    /// fingertips it tipped on.
    pub placement_fingers: [bool; 4],
    /// The object's shape (its frame): the faces fingers lift off and are placed on
    /// (Section VII-D3: the object's shape is known).
    pub shape: ObjectShape,
    /// The fingertips' radius about their sites (m).
    pub tip_radius_m: f64,
    /// Gravity's direction in the hand frame (the cuboid scene: along the palm's +z, the
    /// fingers pointing down).
    pub gravity: Unit<Vector3<f64>>,
    /// Margin (m) by which the object's centre, seen along gravity, must lie inside the
    /// support polygon of the contacts it is left resting on when a finger lifts; `0` (the
    /// default) turns the stance check off: over Table III's four conditions it measured no
    /// better than without it (docs/notes/2026-12-18-rolling-stance.md).
    pub stance_margin_m: f64,
}

impl Default for ExecutionSettings {
    fn default() -> Self {
        Self {
            tasks: 4,
            lift_m: 0.012,
            press_m: 0.0015,
            reach_m: 0.004,
            move_timeout_s: 1.0,
            timeout_factor: 3.0,
            angle_done_fraction: 0.9,
            place_tolerance_m: 0.004,
            placement_fingers: [true, true, true, false],
            shape: ObjectShape::Box {
                half: Vector3::new(0.025, 0.025, 0.045),
            },
            tip_radius_m: 0.012,
            gravity: Vector3::z_axis(),
            stance_margin_m: 0.0,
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
    /// A place that ended without contact, again: straight into the face under the fingertip.
    PlaceHere,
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

/// Where a re-positioned finger goes: a point in the object's frame, or about the object's
/// centre in the hand's axes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Object(Vector3<f64>),
    Centred(Vector3<f64>),
}

impl Target {
    /// The point in the hand frame, with the object at `object`.
    fn in_hand(&self, object: &Isometry3<f64>) -> Vector3<f64> {
        match self {
            Target::Object(p) => object.transform_point(&Point3::from(*p)).coords,
            Target::Centred(p) => object.translation.vector + p,
        }
    }
}

/// A fingertip's contact with the object (hand frame): the point and the face's outward normal.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Contact {
    finger: usize,
    point: Vector3<f64>,
    normal: Vector3<f64>,
}

/// A finger on its way to a new contact: lift, travel, place.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Reposition {
    finger: usize,
    mv: Move,
    /// When the move began (s).
    since: f64,
    /// The move's fingertip target, hand frame.
    aim: Vector3<f64>,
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
    /// Fingers still to re-position in the current stage (finger, target), in order; the
    /// first one is moving.
    queue: Vec<(usize, Target)>,
    moving: Option<Reposition>,
    /// Whether every finger of the current re-positioning segment touched at its place.
    log_completed: bool,
    /// The rolling segment's goal: its target orientation and when it was last sent (s).
    rolling_goal: Option<(UnitQuaternion<f64>, f64)>,
    /// Whether the placement before the first task has been planned.
    placement_planned: bool,
    /// Fingers the placement moved.
    pub placed: Vec<usize>,
    /// The finger being moved for the stance, while it is in the queue.
    stance_finger: Option<usize>,
    /// Fingers moved for the stance, in order (model order indices).
    pub stance_moves: Vec<usize>,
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
            queue: Vec::new(),
            moving: None,
            log_completed: true,
            rolling_goal: None,
            placement_planned: false,
            placed: Vec::new(),
            stance_finger: None,
            stance_moves: Vec::new(),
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

    /// The rolling segment running now: its task (from 0) and when it started (s).
    pub fn rolling_segment(&self) -> Option<(usize, f64)> {
        let (t0, _) = self.seg_start?;
        if self.done {
            return None;
        }
        let k = *self.plan.order.get(self.pos)?;
        self.rolling(k).map(|_| (self.task, t0))
    }

    /// Whether every rolling task has run.
    pub fn finished(&self) -> bool {
        self.done
    }

    /// The plan's roll per task: Σ over the order's rolling segments of ‖ω‖·T (rad), and the
    /// axis of the first one.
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

    /// ℓ of each finger (model order) in segment k.
    fn contributing(&self, k: usize) -> [bool; 4] {
        Self::model_order(&self.plan.segments[k].roles).map(|r| r == FingerRole::Contributing)
    }

    /// Per-finger values in the segmenter's order (thumb, index, middle, ring) in the model's
    /// (index, middle, ring, thumb).
    fn model_order<T: Copy>(points: &[T; 4]) -> [T; 4] {
        let mut out = *points;
        for (s, f) in SEGMENTER_FINGERS.iter().enumerate() {
            out[f.index()] = points[s];
        }
        out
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
        self.queue.clear();
        self.pos += 1;
        if self.pos == self.plan.order.len() {
            let (_, axis) = self.planned_roll();
            let start = self.task_start.take().unwrap_or(o.object);
            self.task_rolls.push(roll_about(&start, &o.object, &axis));
            self.pos = 0;
            self.task += 1;
            if self.task >= self.s.tasks {
                self.done = true;
            }
        }
    }

    /// The fingers of `targets` (model order; `None`: stays) further than the tolerance from
    /// their target, the thumb last (the others hold the object while it is away).
    fn queue_of(&self, targets: [Option<Target>; 4], o: &Observation) -> Vec<(usize, Target)> {
        (0..4)
            .filter_map(|i| Some((i, targets[i]?)))
            .filter(|(i, t)| {
                (t.in_hand(&o.object) - o.fingertips[*i]).norm() > self.s.place_tolerance_m
            })
            .collect()
    }

    /// Advances on an observation; returns the goal to publish when it changes.
    pub fn step(&mut self, o: &Observation) -> Option<GoalCommand> {
        if self.done {
            return None;
        }
        // Before the first task: every finger to where the first rolling segment has it.
        if !self.placement_planned {
            self.placement_planned = true;
            let first = self
                .plan
                .order
                .iter()
                .copied()
                .find(|&k| self.rolling(k).is_some());
            if let Some(k) = first {
                // Where every roll of the demonstrations had the fingers beside the object
                // (their mean positions about its centre in the palm's axes).
                let mean = Self::model_order(&self.plan.segments[k].capture_mean_positions);
                let targets = std::array::from_fn(|i| {
                    self.s.placement_fingers[i].then(|| Target::Centred(Vector3::from(mean[i])))
                });
                self.queue = self.queue_of(targets, o);
                self.placed = self.queue.iter().map(|(f, _)| *f).collect();
            }
        }
        if self.seg_start.is_none() && !self.queue.is_empty() {
            return self.step_queue(o).unwrap_or(None);
        }
        let k = self.plan.order[self.pos];
        self.task_start.get_or_insert(o.object);
        let (t0, pose0) = match self.seg_start {
            Some(s) => s,
            None => {
                self.seg_start = Some((o.t, o.object));
                return self.begin(k, o);
            }
        };
        let seg = &self.plan.segments[k];
        let timeout = self.s.timeout_factor * seg.mean_duration_s + 1.0;
        if let Some((axis, angle)) = self.rolling(k) {
            let turned = roll_about(&pose0, &o.object, &axis);
            let reached = turned >= self.s.angle_done_fraction * angle;
            if reached || o.t - t0 > timeout {
                self.rolling_goal = None;
                self.end_segment(o.t, reached, o);
                return self.step(o);
            }
            // The sliding fingers follow the turning face.
            let (target, sent) = self.rolling_goal?;
            if o.t - sent < SLIDE_UPDATE_S {
                return None;
            }
            return Some(self.rolling_command(k, target, o));
        }
        match self.step_queue(o) {
            Some(goal) => goal,
            None => {
                let completed = self.log_completed;
                self.end_segment(o.t, completed, o);
                self.step(o)
            }
        }
    }

    /// The start of segment k: a rolling goal, or the first re-positioning move (`None`, and
    /// the segment ends at the next step, when nobody needs to move).
    fn begin(&mut self, k: usize, o: &Observation) -> Option<GoalCommand> {
        self.moving = None;
        self.log_completed = true;
        if let Some((axis, angle)) = self.rolling(k) {
            let target = UnitQuaternion::from_axis_angle(&axis, angle) * o.object.rotation;
            return Some(self.rolling_command(k, target, o));
        }
        // Re-positioning: the detached fingers one at a time, each to its x⁽²⁾ in the frame in
        // which the demonstrations agreed on it.
        let contributing = self.contributing(k);
        let seg = &self.plan.segments[k];
        let object = Self::model_order(&seg.attractors);
        let hand = Self::model_order(&seg.capture_attractors);
        let frames = Self::model_order(&seg.attractor_frames);
        let targets = std::array::from_fn(|i| {
            if contributing[i] {
                return None;
            }
            match frames[i] {
                Some(AttractorFrame::Capture) => hand[i].map(|p| Target::Centred(Vector3::from(p))),
                _ => object[i].map(|p| Target::Object(Vector3::from(p))),
            }
        });
        self.queue = self.queue_of(targets, o);
        self.secure_stance(o);
        self.step_queue(o).unwrap_or(None)
    }

    /// The contacts (finger, point, outward normal) the object rests on while `away` is off
    /// it, the fingers of `before` at their targets: the other fingers in contact, when there
    /// are at least three and all are on lower faces (gravity pressing the object onto them,
    /// no finger opposing them); empty otherwise.
    fn resting_on(&self, o: &Observation, away: usize, before: &[(usize, Target)]) -> Vec<Contact> {
        let mut support = Vec::new();
        for i in (0..4).filter(|&i| i != away) {
            let (p, n) = match before.iter().find(|(f, _)| *f == i) {
                Some((_, t)) => self.nearest_face(o, t.in_hand(&o.object)),
                None if o.in_contact[i] => self.nearest_face(o, o.fingertips[i]),
                None => continue,
            };
            support.push(Contact {
                finger: i,
                point: p,
                normal: n,
            });
        }
        let g = self.s.gravity;
        if support.len() < 3 || support.iter().any(|c| c.normal.dot(&g) <= 0.5) {
            support.clear();
        }
        support
    }

    /// Before the first queued lift that would leave the object resting on its lower faces'
    /// contacts alone with less than the stance margin, queues a move of one of those
    /// fingers to where the margin holds (see the module docs). One such move per stage.
    fn secure_stance(&mut self, o: &Observation) {
        self.stance_finger = None;
        if self.s.stance_margin_m <= 0.0 {
            return;
        }
        let g = self.s.gravity;
        let centre = o.object.translation.vector;
        for j in 0..self.queue.len() {
            let lifting = self.queue[j].0;
            // Where each other finger in contact will be when `lifting` goes: at its target
            // if it moves before, where it is otherwise.
            let support = self.resting_on(o, lifting, &self.queue[..j]);
            if support.is_empty() {
                continue;
            }
            let points: Vec<Vector3<f64>> = support.iter().map(|c| c.point).collect();
            if stance_margin(&centre, &points, &g) >= self.s.stance_margin_m {
                return;
            }
            let Some(place) = self.stance_place(o, &support, &centre) else {
                return;
            };
            let finger = place.finger;
            let tip = place.point + place.normal * self.s.tip_radius_m;
            let tip = o.object.inverse_transform_point(&Point3::from(tip));
            self.queue.retain(|(f, _)| *f != finger);
            let at = self
                .queue
                .iter()
                .position(|(f, _)| *f == lifting)
                .unwrap_or(0);
            self.queue.insert(at, (finger, Target::Object(tip.coords)));
            self.stance_finger = Some(finger);
            self.stance_moves.push(finger);
            return;
        }
    }

    /// The place (contact point, face normal) of a supporting finger on its own face, its
    /// lateral place in the hand kept, at which the stance margin holds: of those, the ones
    /// with the most margin up to [`STANCE_SLACK_M`] beyond it (a placed fingertip ends where
    /// it touches, not exactly at its target), and of those the nearest.
    fn stance_place(
        &self,
        o: &Observation,
        support: &[Contact],
        centre: &Vector3<f64>,
    ) -> Option<Contact> {
        let on_face = |p: &Vector3<f64>, n: &Vector3<f64>| {
            let (q, m) = self.nearest_face(o, *p);
            (q - p).norm() < 1e-6 && m.dot(n) > 0.999
        };
        let wanted = self.s.stance_margin_m + STANCE_SLACK_M;
        // (margin up to `wanted`, in grid steps; distance moved; the place)
        let mut best: Option<(i64, f64, Contact)> = None;
        let mut points: Vec<Vector3<f64>> = support.iter().map(|c| c.point).collect();
        for (k, c) in support.iter().enumerate() {
            let (p0, n) = (&c.point, &c.normal);
            let lateral = (Vector3::y() - n * n.y).normalize();
            let across = n.cross(&lateral);
            let steps = |half: f64| (half / STANCE_GRID_M).round() as i32;
            for a in -steps(STANCE_LATERAL_M)..=steps(STANCE_LATERAL_M) {
                for b in -steps(0.05)..=steps(0.05) {
                    let p = p0
                        + lateral * (a as f64 * STANCE_GRID_M)
                        + across * (b as f64 * STANCE_GRID_M);
                    let cost = (p - p0).norm();
                    let inside = [lateral, -lateral, across, -across]
                        .iter()
                        .all(|d| on_face(&(p + d * STANCE_EDGE_M), n));
                    if !on_face(&p, n) || !inside {
                        continue;
                    }
                    points[k] = p;
                    let margin = stance_margin(centre, &points, &self.s.gravity);
                    let m = (margin.min(wanted) / STANCE_GRID_M).floor() as i64;
                    let better = best
                        .as_ref()
                        .is_none_or(|(bm, bc, _)| m > *bm || (m == *bm && cost < *bc));
                    if margin >= self.s.stance_margin_m && better {
                        let place = Contact { point: p, ..*c };
                        best = Some((m, cost, place));
                    }
                }
            }
            points[k] = *p0;
        }
        best.map(|(_, _, place)| place)
    }

    /// Segment k's rolling goal towards `target`. ℓ = 0 while rolling: the finger moved
    /// relative to the object in the demonstrations (it slid on it): it stays where it is in
    /// the hand, on the face as the face turns under it, pressing. With fewer than two
    /// contributing fingers every finger rolls the object.
    fn rolling_command(
        &mut self,
        k: usize,
        target: UnitQuaternion<f64>,
        o: &Observation,
    ) -> GoalCommand {
        let mut contributing = self.contributing(k);
        if contributing.iter().filter(|c| **c).count() < 2 {
            contributing = [true; 4];
        }
        let hold = self.holding_targets(o);
        let r = self.s.tip_radius_m - self.s.press_m;
        let targets: [Vector3<f64>; 4] = std::array::from_fn(|i| {
            if contributing[i] {
                return hold[i];
            }
            let (surface, n) = self.nearest_face(o, o.fingertips[i]);
            surface + n * r
        });
        self.rolling_goal = Some((target, o.t));
        GoalCommand {
            name: format!("task {} segment {k} rolling", self.task + 1),
            contributing,
            attractors: Some(std::array::from_fn(|i| (o.fingertips[i], targets[i]))),
            target_orientation: Some(target),
        }
    }

    /// One step of the queue's first finger: `Some(goal)` while a finger moves (`goal` when
    /// it changes), `None` once the queue is empty.
    fn step_queue(&mut self, o: &Observation) -> Option<Option<GoalCommand>> {
        let &(finger, target) = self.queue.first()?;
        let Some(r) = self.moving.filter(|r| r.finger == finger) else {
            return Some(Some(self.move_command(finger, target, Move::Lift, o)));
        };
        let reached = (o.fingertips[finger] - r.aim).norm() <= self.s.reach_m;
        let touching = o.in_contact[finger];
        let timed_out = o.t - r.since > self.s.move_timeout_s;
        let next = match r.mv {
            Move::Lift if reached || timed_out => Some(Move::Travel),
            Move::Travel if reached || timed_out => Some(Move::Place),
            Move::Place if timed_out && !touching => Some(Move::PlaceHere),
            Move::Place | Move::PlaceHere if (touching && o.t - r.since > 0.1) || timed_out => None,
            _ => return Some(None),
        };
        match next {
            Some(m) => Some(Some(self.move_command(finger, target, m, o))),
            None => {
                self.log_completed &= touching;
                self.moving = None;
                self.queue.remove(0);
                if self.stance_finger == Some(finger) {
                    self.stance_finger = None;
                }
                self.step_queue(o)
            }
        }
    }

    /// What the moves of now are for: the placement before the first task, or a segment's
    /// re-positioning.
    fn stage_name(&self) -> String {
        match self.seg_start {
            None => "placement".into(),
            Some(_) => format!(
                "task {} segment {} re-positioning",
                self.task + 1,
                self.plan.order[self.pos]
            ),
        }
    }

    /// Each fingertip pressed [`ExecutionSettings::press_m`] into the face nearest it.
    fn holding_targets(&self, o: &Observation) -> [Vector3<f64>; 4] {
        std::array::from_fn(|i| {
            let (_, n) = self.nearest_face(o, o.fingertips[i]);
            o.fingertips[i] - n * self.s.press_m
        })
    }

    /// The surface point of the object nearest `p` and the face's outward normal, hand frame.
    fn nearest_face(&self, o: &Observation, p: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let local = o.object.inverse_transform_point(&Point3::from(p)).coords;
        let (q, n) = self.s.shape.nearest_surface(&local);
        (
            o.object.transform_point(&Point3::from(q)).coords,
            o.object.rotation * n,
        )
    }

    /// Lift, travel or place of `finger` towards `target` while the others
    /// hold, pressing: lift off the face under the fingertip by
    /// [`ExecutionSettings::lift_m`], travel to that height above the face point nearest the
    /// target, place: a guarded move into the face that ends on contact (the target is where
    /// the demonstrations had the fingertip on average, not a point of the surface).
    fn move_command(
        &mut self,
        finger: usize,
        target: Target,
        mv: Move,
        o: &Observation,
    ) -> GoalCommand {
        let goal = target.in_hand(&o.object);
        let (surface, n) = self.nearest_face(o, goal);
        let tip = o.fingertips[finger];
        let r = self.s.tip_radius_m;
        let aim = match mv {
            Move::Lift => tip + self.nearest_face(o, tip).1 * self.s.lift_m,
            Move::Travel => surface + n * (r + self.s.lift_m),
            Move::Place => surface + n * (r - self.s.press_m - 0.5 * self.s.lift_m),
            Move::PlaceHere => {
                let (under, n) = self.nearest_face(o, tip);
                under + n * (r - self.s.press_m - 0.5 * self.s.lift_m)
            }
        };
        let mut targets = self.holding_targets(o);
        targets[finger] = aim;
        let mut contributing = [true; 4];
        contributing[finger] = false;
        self.moving = Some(Reposition {
            finger,
            mv,
            since: o.t,
            aim,
        });
        GoalCommand {
            name: format!(
                "{}: {}{} {}",
                self.stage_name(),
                handsync_hand::Finger::ALL[finger].name(),
                if self.stance_finger == Some(finger) {
                    " (stance)"
                } else {
                    ""
                },
                match mv {
                    Move::Lift => "lift",
                    Move::Travel => "travel",
                    Move::Place => "place",
                    Move::PlaceHere => "place again, under the fingertip",
                }
            ),
            contributing,
            attractors: Some(std::array::from_fn(|i| (o.fingertips[i], targets[i]))),
            target_orientation: None,
        }
    }
}

/// While rolling, the sliding fingers' goal follows the face this often (s).
const SLIDE_UPDATE_S: f64 = 0.05;

#[cfg(test)]
mod tests {
    use super::*;
    use handsync_segmenter::{PlanSegment, PlanSettings};

    const CENTRE: [f64; 3] = [0.055, 0.0, 0.035];
    /// Fingertips (model order) at the start of every test.
    const TIPS: [[f64; 3]; 4] = [
        [0.065, -0.03, 0.072],
        [0.045, 0.0, 0.072],
        [0.065, 0.03, 0.072],
        [0.065, -0.02, -0.002],
    ];

    /// `TIPS` about the object's centre, segmenter order (thumb, index, middle, ring).
    fn centred_tips() -> [[f64; 3]; 4] {
        [3, 0, 1, 2].map(|m| std::array::from_fn(|c| TIPS[m][c] - CENTRE[c]))
    }

    /// A segment with roles in segmenter order; detached fingers go 1 cm towards the palm
    /// (−x) of where they are, in the palm's axes about the object's centre.
    fn segment(state: usize, roles: [FingerRole; 4], w: f64) -> PlanSegment {
        let tips = centred_tips();
        let detached = |f: usize| roles[f] == FingerRole::Detached;
        PlanSegment {
            state,
            steps: 10,
            runs: 1,
            mean_duration_s: 1.0,
            roles,
            mean_squared_velocity: [0.0; 4],
            attractors: [None; 4],
            capture_attractors: std::array::from_fn(|f| {
                detached(f).then_some([tips[f][0] - 0.01, tips[f][1], tips[f][2]])
            }),
            attractor_frames: std::array::from_fn(|f| {
                detached(f).then_some(AttractorFrame::Capture)
            }),
            attractor_spread: [None; 4],
            mean_positions: [[0.0; 3]; 4],
            capture_mean_positions: tips,
            mean_pressures: [0.0; 4],
            object_velocity: [0.0, 0.0, 0.0, 0.0, w, 0.0],
        }
    }

    fn plan(segments: Vec<PlanSegment>) -> TaskPlan {
        TaskPlan {
            format_version: 1,
            fingers: ["thumb", "index", "middle", "ring"].map(String::from),
            order: (0..segments.len()).collect(),
            segments,
            runs: vec![],
            demonstrations: vec![],
            settings: PlanSettings::default(),
        }
    }

    fn executor(p: TaskPlan) -> PlanExecutor {
        PlanExecutor::new(
            p,
            ExecutionSettings {
                tasks: 1,
                ..Default::default()
            },
        )
        .unwrap()
    }

    fn at(t: f64, roll: f64, tips: [Vector3<f64>; 4], touching: [bool; 4]) -> Observation {
        Observation {
            t,
            object: Isometry3::from_parts(
                Vector3::from(CENTRE).into(),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), roll)
                    * UnitQuaternion::from_axis_angle(
                        &Vector3::x_axis(),
                        std::f64::consts::FRAC_PI_2,
                    ),
            ),
            fingertips: tips,
            in_contact: touching,
        }
    }

    fn tips() -> [Vector3<f64>; 4] {
        TIPS.map(Vector3::from)
    }

    fn with(finger: usize, p: Vector3<f64>) -> [Vector3<f64>; 4] {
        let mut t = tips();
        t[finger] = p;
        t
    }

    use FingerRole::{Contributing as C, Detached as D};

    /// One task: a roll of 0.3 rad, then the thumb re-positions.
    fn roll_then_thumb() -> PlanExecutor {
        roll_then_thumb_with(ExecutionSettings::default())
    }

    /// The same task with settings `s` (one task).
    fn roll_then_thumb_with(s: ExecutionSettings) -> PlanExecutor {
        let segments = vec![segment(0, [C, C, C, C], 0.3), segment(1, [D, C, C, C], 0.0)];
        PlanExecutor::new(plan(segments), ExecutionSettings { tasks: 1, ..s }).unwrap()
    }

    /// The same task with the stance check at 5 mm, the placement moving `placement`.
    fn stance_checked(placement: [bool; 4]) -> PlanExecutor {
        roll_then_thumb_with(ExecutionSettings {
            placement_fingers: placement,
            stance_margin_m: 0.005,
            ..Default::default()
        })
    }

    #[test]
    fn rolls_then_repositions_the_thumb_through_lift_travel_place() {
        let mut e = roll_then_thumb();
        let all = [true; 4];
        let start = at(0.0, 0.0, tips(), all);
        let g = e
            .step(&start)
            .expect("rolling goal (no placement: every finger in place)");
        let target = g.target_orientation.expect("a target orientation");
        let turn = target * start.object.rotation.inverse();
        assert!((turn.angle() - 0.3).abs() < 1e-9, "‖ω‖·T = 0.3 rad");
        assert_eq!(g.contributing, [true; 4]);
        let again = e
            .step(&at(0.5, 0.1, tips(), all))
            .expect("re-sent while rolling");
        assert_eq!(again.target_orientation, Some(target), "the same target");
        let thumb = tips()[3];
        let lift = e.step(&at(1.0, 0.28, tips(), all)).expect("thumb lifts");
        assert_eq!(lift.contributing, [true, true, true, false]);
        let (from, to) = lift.attractors.unwrap()[3];
        assert!((from - thumb).norm() < 1e-12);
        assert!((to - thumb).norm() > 0.011, "lifted by lift_m");
        let travel = e.step(&at(1.2, 0.28, with(3, to), [true, true, true, false]));
        let above = travel.expect("travel").attractors.unwrap()[3].1;
        let place = e.step(&at(1.5, 0.28, with(3, above), [true, true, true, false]));
        let down = place.expect("place").attractors.unwrap()[3].1;
        assert!(
            e.step(&at(1.55, 0.28, with(3, down), all)).is_none(),
            "waits 0.1 s in contact"
        );
        assert!(e.step(&at(1.7, 0.28, with(3, down), all)).is_none());
        assert!(e.finished());
        assert_eq!(e.log.len(), 2);
        assert!(e.log.iter().all(|l| l.completed));
        assert!((e.task_rolls[0] - 0.28).abs() < 1e-9);
    }

    #[test]
    fn a_finger_moves_for_the_stance_before_the_thumb_lifts_off_an_object_it_would_tip() {
        // The index and ring 5 mm, the middle 10 mm on the palm side of the centre: with the
        // thumb away the cuboid would tip over the index–ring line.
        let mut t = tips();
        t[0].x = 0.050;
        t[1].x = 0.045;
        t[2].x = 0.050;
        let moved = |finger: usize, p: Vector3<f64>| {
            let mut m = t;
            m[finger] = p;
            m
        };
        let mut e = stance_checked([false; 4]);
        let all = [true; 4];
        let roll = e.step(&at(0.0, 0.0, t, all)).expect("rolling goal");
        assert!(roll.target_orientation.is_some(), "{}", roll.name);
        let lift = e.step(&at(1.0, 0.28, t, all)).expect("a lift");
        assert!(lift.name.contains("(stance)"), "{}", lift.name);
        let finger = (0..3)
            .find(|&i| !lift.contributing[i])
            .expect("a finger other than the thumb moves first");
        assert!(lift.contributing[3], "the thumb holds meanwhile");
        assert_eq!(e.stance_moves, vec![finger]);
        let mut away = all;
        away[finger] = false;
        let up = lift.attractors.unwrap()[finger].1;
        let travel = e.step(&at(1.2, 0.28, moved(finger, up), away));
        let above = travel.expect("travel").attractors.unwrap()[finger].1;
        assert!(
            above.x > CENTRE[0],
            "placed beyond the centre, away from the palm: {above:?}"
        );
        assert!(
            (above.y - t[finger].y).abs() <= STANCE_LATERAL_M + 0.004,
            "its lateral place kept"
        );
        let place = e.step(&at(1.5, 0.28, moved(finger, above), away));
        let down = place.expect("place").attractors.unwrap()[finger].1;
        let settled = moved(finger, down);
        assert!(e.step(&at(1.55, 0.28, settled, all)).is_none());
        let thumb = e
            .step(&at(1.7, 0.28, settled, all))
            .expect("then the thumb lifts");
        assert_eq!(thumb.contributing, [true, true, true, false]);
        assert!(!thumb.name.contains("(stance)"), "{}", thumb.name);
    }

    #[test]
    fn a_stance_that_holds_moves_nobody() {
        let mut e = stance_checked(ExecutionSettings::default().placement_fingers);
        let all = [true; 4];
        e.step(&at(0.0, 0.0, tips(), all)).expect("rolling goal");
        let lift = e
            .step(&at(1.0, 0.28, tips(), all))
            .expect("the thumb lifts");
        assert_eq!(lift.contributing, [true, true, true, false]);
        assert!(e.stance_moves.is_empty());
    }

    #[test]
    fn fingers_away_from_where_the_rolls_start_are_placed_first_the_thumb_last() {
        let mut roll = segment(0, [C, C, C, C], 0.3);
        roll.capture_mean_positions[0][0] += 0.01; // thumb
        roll.capture_mean_positions[2][0] -= 0.01; // middle
        let mut e = PlanExecutor::new(
            plan(vec![roll]),
            ExecutionSettings {
                tasks: 1,
                placement_fingers: [true; 4],
                ..Default::default()
            },
        )
        .unwrap();
        let mut names = Vec::new();
        let mut now = tips();
        for i in 0..12 {
            let touching = [true; 4];
            if let Some(g) = e.step(&at(0.2 * i as f64, 0.0, now, touching)) {
                if let Some(pairs) = g.attractors {
                    let moving = (0..4).filter(|f| !g.contributing[*f]).collect::<Vec<_>>();
                    assert!(moving.len() <= 1, "{}: one finger at a time", g.name);
                    for f in moving {
                        now[f] = pairs[f].1;
                    }
                }
                names.push(g.name);
            }
        }
        assert_eq!(
            &names[..7],
            &[
                "placement: middle lift",
                "placement: middle travel",
                "placement: middle place",
                "placement: thumb lift",
                "placement: thumb travel",
                "placement: thumb place",
                "task 1 segment 0 rolling",
            ],
            "{names:?}"
        );
        assert_eq!(e.placed, vec![1, 3]);
    }

    #[test]
    fn sliding_fingers_stay_on_the_turning_face_while_the_others_roll_it() {
        let mut e = executor(plan(vec![segment(0, [C, C, D, D], 0.3)]));
        let g = e
            .step(&at(0.0, 0.0, tips(), [true; 4]))
            .expect("rolling goal");
        assert_eq!(
            g.contributing,
            [true, false, false, true],
            "middle and ring slide"
        );
        let later = at(0.5, 0.2, tips(), [true; 4]);
        let g = e.step(&later).expect("the goal follows the face");
        let s = ExecutionSettings::default();
        for f in [1, 2] {
            let x2 = g.attractors.unwrap()[f].1;
            let local = later
                .object
                .inverse_transform_point(&Point3::from(x2))
                .coords;
            let (q, n) = s.shape.nearest_surface(&local);
            let height = (local - q).dot(&n);
            assert!(
                (height - (s.tip_radius_m - s.press_m)).abs() < 1e-9,
                "finger {f}: {height} above the face"
            );
        }
    }

    #[test]
    fn a_palm_frame_attractor_moves_with_the_object_but_not_with_its_turn() {
        let mut e = executor(plan(vec![
            segment(0, [C, C, C, C], 0.3),
            segment(1, [C, D, C, C], 0.0),
        ]));
        e.step(&at(0.0, 0.0, tips(), [true; 4]));
        let lift = e
            .step(&at(1.0, 0.28, tips(), [true; 4]))
            .expect("index lifts");
        assert_eq!(lift.contributing, [false, true, true, true]);
        let up = lift.attractors.unwrap()[0].1;
        let mut o = at(1.2, 0.28, with(0, up), [false, true, true, true]);
        o.object.translation.vector.x += 0.004;
        let travel = e.step(&o).expect("travel");
        let above = travel.attractors.unwrap()[0].1;
        // x⁽²⁾ = centre + (index − centre) − 1 cm x, in the palm's axes; above it on the face.
        let x2 = o.object.translation.vector + (tips()[0] - Vector3::from(CENTRE))
            - Vector3::new(0.01, 0.0, 0.0);
        let (surface, n) = e.nearest_face(&o, x2);
        let s = ExecutionSettings::default();
        assert!((above - (surface + n * (s.tip_radius_m + s.lift_m))).norm() < 1e-9);
    }

    #[test]
    fn a_place_without_contact_goes_once_more_into_the_face_under_the_fingertip() {
        let mut e = roll_then_thumb();
        let all = [true; 4];
        let off = [true, true, true, false];
        e.step(&at(0.0, 0.0, tips(), all));
        let lift = e.step(&at(1.0, 0.28, tips(), all)).expect("thumb lifts");
        let up = lift.attractors.unwrap()[3].1;
        let above = e
            .step(&at(1.2, 0.28, with(3, up), off))
            .unwrap()
            .attractors
            .unwrap()[3]
            .1;
        e.step(&at(1.5, 0.28, with(3, above), off)).expect("place");
        let stuck = at(2.6, 0.28, with(3, above), off);
        let again = e.step(&stuck).expect("placed again after the timeout");
        assert!(
            again
                .name
                .ends_with("thumb place again, under the fingertip"),
            "{}",
            again.name
        );
        let aim = again.attractors.unwrap()[3].1;
        let (under, n) = e.nearest_face(&stuck, above);
        let s = ExecutionSettings::default();
        let depth = s.tip_radius_m - s.press_m - 0.5 * s.lift_m;
        assert!((aim - (under + n * depth)).norm() < 1e-9);
        assert!(e.step(&at(3.7, 0.28, with(3, above), off)).is_none());
        assert!(e.finished(), "a second timeout ends the move");
        assert!(
            !e.log[1].completed,
            "the segment ended without the thumb's contact"
        );
    }

    #[test]
    fn a_plan_that_rolls_nothing_is_refused() {
        let p = plan(vec![segment(1, [D, C, C, C], 0.0)]);
        assert!(PlanExecutor::new(p, ExecutionSettings::default()).is_err());
    }
}
