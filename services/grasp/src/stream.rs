//! One re-solve of the plan stream: from the latest per-finger inputs (contacts, fingertips,
//! object state, task goal) to the plan the controller follows.
//!
//! Which fingers form the grasp: those whose latest contact is fresh, says "in contact" and
//! whose finger the task does not exempt (detached or idle, Section VII-D2). Over them the
//! force-closure LP of Eq. 15 is solved about the object's centre of mass (the contact centroid
//! without a fresh object state); x⁽²⁾ comes from Eq. 16 (hold) or, when the task asks the
//! object to move toward a target pose, Eq. 17 with ζ̇_o^d from [`desired_velocity`]. In a
//! force-closure plan x⁽¹⁾ is the fingertip held at its [`Anchors`] anchor while the contact
//! lasts, and each detached finger gets an uncoupled plan from its fingertip to its attractor.
//! No bus here: the service maps messages to these types and the [`StreamPlan`] back.

use std::fmt;
use std::time::Duration;

use handsync_hand::Finger;
use nalgebra::{UnitQuaternion, Vector3};

use crate::anchors::Anchors;
use crate::planner::{ContactObservation, DesiredObjectVelocity, GraspPlanner, PlanOutput};

/// What a finger does in the task (the task goal's role; an unspecified role contributes).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum FingerRole {
    /// Coupled: the finger holds and moves the object.
    #[default]
    Contributing,
    /// Updating its contact: exempt from the coupling, moved to its attractor x⁽²⁾
    /// (Section VII-D2).
    Detached,
    /// Not used by the task.
    Idle,
}

impl FingerRole {
    /// Whether the task takes the finger out of the grasp (detached or idle).
    pub fn is_exempt(self) -> bool {
        matches!(self, FingerRole::Detached | FingerRole::Idle)
    }
}

/// A reported contact, hand frame: a [`ContactObservation`] whose point may be missing (then
/// the finger's fingertip, by forward kinematics, stands in).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactReading {
    /// The contact point, when the sensor gives one (m).
    pub point: Option<Vector3<f64>>,
    /// n̂, toward the object.
    pub normal: Vector3<f64>,
    /// (t̂, ô), when the sensor gives them.
    pub tangents: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl ContactReading {
    /// The observation with the point given, or else `fingertip`.
    pub fn observation(&self, fingertip: Option<Vector3<f64>>) -> Option<ContactObservation> {
        Some(ContactObservation {
            position: self.point.or(fingertip)?,
            normal: self.normal,
            tangents: self.tangents,
        })
    }
}

/// A time on the plan stream's clock: the inputs' own stamps (the simulation's clock, so that
/// a lockstep simulation re-plans at its own pace whatever the machine's load) or the
/// service's wall clock since it started. Only differences are used.
pub type StreamTime = Duration;

/// The latest contact report of one finger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSample {
    /// The contact, or `None` when the finger reports no contact.
    pub contact: Option<ContactReading>,
    /// When it was measured (or arrived), on the stream's clock.
    pub received: StreamTime,
}

/// The latest object state (hand frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectSample {
    /// Centre of mass (m).
    pub position: Vector3<f64>,
    /// Orientation, when known (needed for a rotation toward the target).
    pub orientation: Option<UnitQuaternion<f64>>,
    /// When it was measured (or arrived), on the stream's clock.
    pub received: StreamTime,
}

/// The latest task goal (hand frame).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GoalSample {
    /// Where the object should go.
    pub target_position: Option<Vector3<f64>>,
    /// How the object should be turned.
    pub target_orientation: Option<UnitQuaternion<f64>>,
    /// Per finger, model order ([`Finger::index`]).
    pub roles: [FingerRole; 4],
    /// A detached finger's move, per finger: the goal's attractor pair (its first x⁽¹⁾, its
    /// last x⁽²⁾).
    pub detached_pairs: [Option<(Vector3<f64>, Vector3<f64>)>; 4],
}

/// Everything one re-solve reads.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StreamInputs {
    /// Per finger, model order.
    pub contacts: [Option<ContactSample>; 4],
    /// The four fingertip positions (FK of the latest joint state) and when they arrived.
    pub fingertips: Option<([Vector3<f64>; 4], StreamTime)>,
    /// The object.
    pub object: Option<ObjectSample>,
    /// The task.
    pub goal: Option<GoalSample>,
}

/// Settings of the plan stream besides the planner's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamConfig {
    /// A contact, fingertip or object state older than this is not used.
    pub stale_after: Duration,
    /// Gain (1/s) of the object DS toward the goal's target pose.
    pub object_gain: f64,
    /// Cap on the desired object speed (m/s).
    pub max_object_speed: f64,
    /// Cap on the desired object angular speed (rad/s).
    pub max_object_angular_speed: f64,
}

/// A finger in contact that could not be used: it gave no point and no fresh fingertip
/// position stands in for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MissingPoint(pub Finger);

impl fmt::Display for MissingPoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} point is missing", self.0.name())
    }
}

/// A detached finger's uncoupled plan: the task goal's own attractor pair.
///
/// x⁽¹⁾ is where the goal started the move, not the fingertip now: the plan is re-sent every
/// re-solve, and a pair re-anchored at the fingertip would restart the move at α = 1 (Eq. 7)
/// each time, so that Eq. 5 never advanced z along it (docs/notes/2026-12-18-rolling-ii-detached-moves.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetachedPlan {
    /// The finger.
    pub finger: Finger,
    /// x⁽¹⁾: the goal's start of the move.
    pub x1: Vector3<f64>,
    /// x⁽²⁾: the goal's attractor.
    pub x2: Vector3<f64>,
}

/// What one re-solve concluded.
#[derive(Debug, Clone, PartialEq)]
pub enum StreamPlan<'a> {
    /// Not solvable as given (fewer than 2 fingers, or a grasp the planner rejected): why.
    Invalid(String),
    /// The LP's result over the grasp's fingers.
    Solved {
        /// The planner's output, contacts in the order of `fingers`.
        output: &'a PlanOutput,
        /// The finger of each contact.
        fingers: Vec<Finger>,
        /// Each contact's x⁽¹⁾ for the controller: the anchored fingertip (force closure
        /// only), `None` where no fresh fingertip was known (then the contact point).
        fingertips: Vec<Option<Vector3<f64>>>,
        /// The task's detached fingers (force closure only).
        detached: Vec<DetachedPlan>,
        /// Remarks for the plan's message (a finger left out, a stand-in used).
        notes: Vec<String>,
    },
}

/// One re-solve's plan and the contacts it could not use.
#[derive(Debug, Clone, PartialEq)]
pub struct Replan<'a> {
    /// The plan.
    pub plan: StreamPlan<'a>,
    /// Fingers in contact left out for want of a point.
    pub unusable: Vec<MissingPoint>,
}

/// The plan stream's state between re-solves: the in-place planner and the x⁽¹⁾ anchors.
pub struct PlanStream {
    planner: GraspPlanner,
    anchors: Anchors,
    /// The commanded object motion the anchors were set under (the goal's targets).
    motion: Option<ObjectTargets>,
    config: StreamConfig,
}

/// A goal's target pose of the object.
type ObjectTargets = (Option<Vector3<f64>>, Option<UnitQuaternion<f64>>);

impl PlanStream {
    /// A stream around `planner`.
    pub fn new(planner: GraspPlanner, config: StreamConfig) -> Self {
        Self {
            planner,
            anchors: Anchors::default(),
            motion: None,
            config,
        }
    }

    /// One re-solve from the latest `inputs` at time `now`. The x⁽¹⁾ anchors start afresh
    /// when the goal's target pose changes: a finger that moved with the object under the last
    /// motion (e.g. by less than [`crate::ANCHOR_SLIP`] over a roll) would otherwise be pulled
    /// back to where that motion began, and the object with it.
    #[doc(alias = "Eq. 15")]
    pub fn replan(&mut self, inputs: &StreamInputs, now: StreamTime) -> Replan<'_> {
        let motion = inputs
            .goal
            .as_ref()
            .map(|g| (g.target_position, g.target_orientation));
        if motion != self.motion {
            self.anchors = Anchors::default();
            self.motion = motion;
        }
        let fresh = |t: StreamTime| now.saturating_sub(t) <= self.config.stale_after;
        let tips = inputs.fingertips.filter(|(_, t)| fresh(*t)).map(|(p, _)| p);
        let goal = inputs.goal.as_ref();
        let mut fingers = Vec::with_capacity(4);
        let mut observations = Vec::with_capacity(4);
        let mut notes = Vec::new();
        let mut unusable = Vec::new();
        for (f, sample) in Finger::ALL.into_iter().zip(&inputs.contacts) {
            let Some(ContactSample {
                contact: Some(contact),
                received,
            }) = sample
            else {
                continue;
            };
            if !fresh(*received) || goal.is_some_and(|g| g.roles[f.index()].is_exempt()) {
                continue;
            }
            match contact.observation(tips.map(|t| t[f.index()])) {
                Some(o) => {
                    fingers.push(f);
                    observations.push(o);
                }
                None => {
                    let e = MissingPoint(f);
                    notes.push(format!(
                        "{} not used: {e} (no fresh joint state for FK)",
                        f.name()
                    ));
                    unusable.push(e);
                }
            }
        }
        let names = fingers
            .iter()
            .map(|f| f.name())
            .collect::<Vec<_>>()
            .join(", ");
        if observations.len() < 2 {
            let mut msg = format!(
                "{} finger(s) in contact ({}); a grasp needs at least 2",
                observations.len(),
                if names.is_empty() { "none" } else { &names }
            );
            append_notes(&mut msg, &notes);
            return Replan {
                plan: StreamPlan::Invalid(msg),
                unusable,
            };
        }
        let object = inputs.object.filter(|o| fresh(o.received));
        let com = match &object {
            Some(o) => o.position,
            None => {
                notes.push("COM: contact centroid (no fresh object state)".into());
                observations
                    .iter()
                    .map(|o| o.position)
                    .sum::<Vector3<f64>>()
                    / observations.len() as f64
            }
        };
        let velocity = desired_velocity(goal, object.as_ref(), &self.config);
        let output = match self.planner.plan(&observations, &com, &velocity) {
            Ok(out) => out,
            Err(e) => {
                let mut msg = format!("grasp of {names} rejected: {e}");
                append_notes(&mut msg, &notes);
                return Replan {
                    plan: StreamPlan::Invalid(msg),
                    unusable,
                };
            }
        };
        let mut fingertips: Vec<_> = fingers.iter().map(|f| tips.map(|t| t[f.index()])).collect();
        let mut detached = Vec::new();
        if output.outcome.is_force_closure() {
            for (tip, f) in fingertips.iter_mut().zip(&fingers) {
                *tip = tip.map(|t| self.anchors.anchor(f.index(), t));
            }
            let in_plan: Vec<usize> = fingers.iter().map(|f| f.index()).collect();
            self.anchors.keep_only(&in_plan);
            detached = detached_plans(goal);
            if fingertips.iter().any(Option::is_none) {
                notes.push("x1 at the contact point (no fresh joint state for FK)".into());
            }
        }
        Replan {
            plan: StreamPlan::Solved {
                output,
                fingers,
                fingertips,
                detached,
                notes,
            },
            unusable,
        }
    }
}

/// `"; note"` for each note.
fn append_notes(msg: &mut String, notes: &[String]) {
    for n in notes {
        msg.push_str("; ");
        msg.push_str(n);
    }
}

/// The task's detached fingers (Section VII-D2: exempt from the coupling, moved to their
/// attractors x⁽²⁾): uncoupled plans along the goal's attractor pairs.
fn detached_plans(goal: Option<&GoalSample>) -> Vec<DetachedPlan> {
    let Some(goal) = goal else {
        return Vec::new();
    };
    Finger::ALL
        .into_iter()
        .filter(|f| goal.roles[f.index()] == FingerRole::Detached)
        .filter_map(|f| {
            let (x1, x2) = goal.detached_pairs[f.index()]?;
            Some(DetachedPlan { finger: f, x1, x2 })
        })
        .collect()
}

/// ζ̇_o^d for Eq. 17 from the task goal: a linear DS toward the goal's target pose,
/// v = k (p_target − p), ω = k · rotvec(q_target q⁻¹), each capped, hand-frame axes. Needs an
/// object state; without a goal, a target or an object state → Eq. 16 (hold).
#[doc(alias = "Eq. 17")]
pub fn desired_velocity(
    goal: Option<&GoalSample>,
    object: Option<&ObjectSample>,
    config: &StreamConfig,
) -> DesiredObjectVelocity {
    let (Some(goal), Some(object)) = (goal, object) else {
        return DesiredObjectVelocity::Hold;
    };
    let cap = |v: Vector3<f64>, max: f64| {
        let n = v.norm();
        if n > max { v * (max / n) } else { v }
    };
    let linear = goal
        .target_position
        .map(|t| {
            cap(
                (t - object.position) * config.object_gain,
                config.max_object_speed,
            )
        })
        .unwrap_or_else(Vector3::zeros);
    let angular = goal
        .target_orientation
        .zip(object.orientation)
        .map(|(t, q)| {
            cap(
                (t * q.inverse()).scaled_axis() * config.object_gain,
                config.max_object_angular_speed,
            )
        })
        .unwrap_or_else(Vector3::zeros);
    if linear == Vector3::zeros() && angular == Vector3::zeros() {
        DesiredObjectVelocity::Hold
    } else {
        DesiredObjectVelocity::Hand { linear, angular }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Friction, PlannerConfig, Stiffness};

    const CONFIG: StreamConfig = StreamConfig {
        stale_after: Duration::from_millis(100),
        object_gain: 1.0,
        max_object_speed: 0.05,
        max_object_angular_speed: 0.5,
    };

    fn stream() -> PlanStream {
        let friction = Friction::new(0.8, 0.1).unwrap();
        let config = PlannerConfig::new(friction, Stiffness::isotropic(200.0).unwrap());
        PlanStream::new(GraspPlanner::new(config).unwrap(), CONFIG)
    }

    /// Index, middle and thumb on a ring of radius 3 cm about the origin, normals inward;
    /// the ring finger reports no contact.
    fn ring_grasp(now: StreamTime) -> StreamInputs {
        let mut inputs = StreamInputs::default();
        for (f, angle) in [
            (Finger::Index, 0.0),
            (Finger::Middle, 120.0),
            (Finger::Thumb, 240.0),
        ] {
            let a: f64 = f64::to_radians(angle);
            let p = Vector3::new(a.cos(), a.sin(), 0.0) * 0.03;
            inputs.contacts[f.index()] = Some(ContactSample {
                contact: Some(ContactReading {
                    point: Some(p),
                    normal: -p,
                    tangents: None,
                }),
                received: now,
            });
        }
        inputs.contacts[Finger::Ring.index()] = Some(ContactSample {
            contact: None,
            received: now,
        });
        inputs
    }

    fn tips(offset: f64) -> [Vector3<f64>; 4] {
        [0.0, 1.0, 2.0, 3.0].map(|k| Vector3::new(k * 0.01 + offset, 0.05, 0.0))
    }

    #[test]
    fn fresh_in_contact_fingers_form_a_force_closure_grasp() {
        let now = Duration::from_secs(10);
        let mut s = stream();
        let mut inputs = ring_grasp(now);
        inputs.object = Some(ObjectSample {
            position: Vector3::zeros(),
            orientation: None,
            received: now,
        });
        let r = s.replan(&inputs, now);
        assert!(r.unusable.is_empty());
        let StreamPlan::Solved {
            output,
            fingers,
            fingertips,
            detached,
            notes,
        } = r.plan
        else {
            panic!("expected a plan: {:?}", r.plan);
        };
        assert!(output.outcome.is_force_closure(), "{:?}", output.outcome);
        assert!(!output.manipulation, "no goal: Eq. 16");
        assert_eq!(fingers, [Finger::Index, Finger::Middle, Finger::Thumb]);
        assert_eq!(fingertips, [None; 3], "no fingertips known");
        assert!(detached.is_empty());
        assert_eq!(
            notes,
            ["x1 at the contact point (no fresh joint state for FK)"]
        );
    }

    #[test]
    fn x1_is_the_anchored_fingertip_and_detached_fingers_get_their_own_plan() {
        let now = Duration::from_secs(10);
        let mut s = stream();
        let mut inputs = ring_grasp(now);
        inputs.fingertips = Some((tips(0.0), now));
        let mut goal = GoalSample::default();
        goal.roles[Finger::Ring.index()] = FingerRole::Detached;
        let start = Vector3::new(0.0, 0.02, 0.08);
        goal.detached_pairs[Finger::Ring.index()] = Some((start, Vector3::new(0.0, 0.0, 0.1)));
        inputs.goal = Some(goal);
        let StreamPlan::Solved {
            fingertips,
            detached,
            notes,
            ..
        } = s.replan(&inputs, now).plan
        else {
            panic!("expected a plan");
        };
        let t = tips(0.0);
        assert_eq!(fingertips, [Some(t[0]), Some(t[1]), Some(t[3])]);
        assert_eq!(
            detached,
            [DetachedPlan {
                finger: Finger::Ring,
                x1: start,
                x2: Vector3::new(0.0, 0.0, 0.1),
            }]
        );
        assert_eq!(notes, ["COM: contact centroid (no fresh object state)"]);
        // 2 mm later the fingertips have moved: x⁽¹⁾ stays at the anchor, and the detached
        // finger's pair stays the goal's (its move is not restarted from where it is now).
        inputs.fingertips = Some((tips(0.002), now));
        let StreamPlan::Solved {
            fingertips,
            detached,
            ..
        } = s.replan(&inputs, now).plan
        else {
            panic!("expected a plan");
        };
        assert_eq!(fingertips, [Some(t[0]), Some(t[1]), Some(t[3])]);
        assert_eq!(detached[0].x1, start);
        // A new target pose: the anchors start again where the fingertips are.
        if let Some(g) = inputs.goal.as_mut() {
            g.target_orientation = Some(UnitQuaternion::from_euler_angles(0.0, 0.2, 0.0));
        }
        let StreamPlan::Solved { fingertips, .. } = s.replan(&inputs, now).plan else {
            panic!("expected a plan");
        };
        let moved = tips(0.002);
        assert_eq!(fingertips, [Some(moved[0]), Some(moved[1]), Some(moved[3])]);
    }

    #[test]
    fn stale_exempt_and_pointless_contacts_leave_too_few_fingers() {
        let now = Duration::from_secs(10);
        let mut s = stream();
        let mut inputs = ring_grasp(now);
        // the middle's contact is old, the task idles the index, the thumb gives no point
        inputs.contacts[Finger::Middle.index()]
            .as_mut()
            .unwrap()
            .received = now - Duration::from_millis(200);
        let mut goal = GoalSample::default();
        goal.roles[Finger::Index.index()] = FingerRole::Idle;
        inputs.goal = Some(goal);
        let thumb = inputs.contacts[Finger::Thumb.index()].as_mut().unwrap();
        thumb.contact.as_mut().unwrap().point = None;
        let r = s.replan(&inputs, now);
        assert_eq!(r.unusable, [MissingPoint(Finger::Thumb)]);
        assert_eq!(
            r.plan,
            StreamPlan::Invalid(
                "0 finger(s) in contact (none); a grasp needs at least 2; thumb not used: \
                 thumb point is missing (no fresh joint state for FK)"
                    .into()
            )
        );
        // with a fresh fingertip the thumb's point comes from FK
        inputs.fingertips = Some((tips(0.0), now));
        let r = s.replan(&inputs, now);
        assert!(r.unusable.is_empty());
        let StreamPlan::Invalid(why) = r.plan else {
            panic!("one finger is no grasp");
        };
        assert!(why.starts_with("1 finger(s) in contact (thumb)"), "{why}");
    }

    #[test]
    fn velocity_points_to_the_target_and_is_capped() {
        let object = ObjectSample {
            position: Vector3::zeros(),
            orientation: Some(UnitQuaternion::identity()),
            received: Duration::from_secs(10),
        };
        let goal = GoalSample {
            target_position: Some(Vector3::new(0.01, 0.0, 0.0)),
            target_orientation: Some(UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0)),
            ..Default::default()
        };
        let DesiredObjectVelocity::Hand { linear, angular } =
            desired_velocity(Some(&goal), Some(&object), &CONFIG)
        else {
            panic!("expected a twist");
        };
        assert!((linear - Vector3::new(0.01, 0.0, 0.0)).norm() < 1e-12);
        assert!((angular - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-12);
        assert_eq!(
            desired_velocity(None, Some(&object), &CONFIG),
            DesiredObjectVelocity::Hold
        );
        assert_eq!(
            desired_velocity(Some(&goal), None, &CONFIG),
            DesiredObjectVelocity::Hold
        );
    }
}
