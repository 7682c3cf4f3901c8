//! The latest inputs of the streaming planner, written by the bus callbacks and read by the
//! re-solve loop: per-finger contacts, fingertip positions (FK of the joint state), object
//! state and task goal. Everything is in the palm frame; messages naming another frame are
//! rejected.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use handsync_bus::parse_finger;
use handsync_grasp::{
    ContactReading, ContactSample, FingerRole, GoalSample, ObjectSample, ObjectShape, StreamInputs,
    StreamTime,
};
use handsync_hand::HandModel;
use handsync_proto::v1 as pb;
use nalgebra::SVector;
use tokio::sync::Notify;

use crate::clock::StreamClock;
use crate::rejects::Rejects;
use crate::wire::{self, InputError};

/// The only frame the streaming planner accepts (an empty `frame` string is read as palm).
pub const PALM: &str = "palm";

fn check_frame(frame: &str) -> Result<(), InputError> {
    if frame.is_empty() || frame == PALM {
        Ok(())
    } else {
        Err(InputError::Invalid(format!(
            "frame {frame:?}: the grasp service works in the palm frame"
        )))
    }
}

/// Everything the loop reads: the re-solve's inputs and when to re-solve.
#[derive(Debug, Clone, Default)]
pub struct Inputs {
    /// The latest per-finger inputs of the plan stream.
    pub latest: StreamInputs,
    /// The newest input's time on the stream's clock (now, on the sim clock).
    pub newest: StreamTime,
    /// When the last contact message (or, with shape contacts, object state) arrived, on this
    /// machine's clock whatever the stream's: what tells that the inputs stopped.
    pub last_contact_message: Option<Instant>,
    /// Set by every accepted contact message, cleared by the loop when it re-solves.
    pub new_contacts: bool,
}

/// Inputs + the loop's wake-up + the rejection counters, shared with the callbacks.
pub struct Shared {
    pub inputs: Mutex<Inputs>,
    pub wake: Notify,
    pub rejects: Rejects,
    pub clock: StreamClock,
    hand: HandModel,
    /// `--shape-contacts`: contacts from the object's shape, pose and FK.
    shape: Option<ShapeSource>,
}

/// Contact frames from the object's known shape (Section VII-D3).
#[derive(Debug, Clone, Copy)]
pub struct ShapeSource {
    pub shape: ObjectShape,
    pub tolerance: f64,
    /// A fingertip position older than the object state by more than this is not used.
    pub fresh: std::time::Duration,
}

impl Shared {
    #[cfg(test)]
    pub fn wall() -> Arc<Shared> {
        Self::new(StreamClock::named("wall").expect("wall clock"), None)
    }

    /// Inputs timed on `clock`; with `shape`, contacts from the object's shape instead of
    /// contact messages.
    pub fn new(clock: StreamClock, shape: Option<ShapeSource>) -> Arc<Shared> {
        Arc::new(Shared {
            inputs: Mutex::new(Inputs::default()),
            wake: Notify::new(),
            rejects: Rejects::default(),
            clock,
            hand: HandModel::allegro_left(),
            shape,
        })
    }

    fn update(&self, f: impl FnOnce(&mut Inputs)) {
        if let Ok(mut i) = self.inputs.lock() {
            f(&mut i);
        }
    }

    /// A contact frame from `key` (`.../contact/<finger>` or `.../debug/contact/<finger>`).
    pub fn on_contact(&self, m: pb::ContactFrame, key: &str) {
        match contact_sample(&m, key, &self.clock) {
            Ok((index, sample)) => {
                self.update(|i| {
                    i.last_contact_message = Some(Instant::now());
                    i.newest = StreamClock::advance(i.newest, sample.received);
                    i.latest.contacts[index] = Some(sample);
                    i.new_contacts = true;
                });
                self.wake.notify_one();
            }
            Err(e) => self.rejects.reject("contact frame", &e),
        }
    }

    /// Joint state → the four fingertip positions (palm frame, `services/hand` FK).
    pub fn on_joint_state(&self, m: pb::JointState) {
        let Ok(q) = <[f64; 16]>::try_from(m.position.as_slice()) else {
            self.rejects
                .reject("joint state", &"position does not have 16 values");
            return;
        };
        let at = match self.clock.time_of(m.header.as_ref()) {
            Ok(t) => t,
            Err(e) => return self.rejects.reject("joint state", &e),
        };
        let q = SVector::<f64, 16>::from(q);
        let tips = handsync_hand::Finger::ALL.map(|f| {
            self.hand
                .fingertip_position(f, &HandModel::finger_joints(&q, f))
        });
        self.update(|i| {
            i.newest = StreamClock::advance(i.newest, at);
            i.latest.fingertips = Some((tips, at));
        });
    }

    pub fn on_object_state(&self, m: pb::ObjectState) {
        match object_sample(&m, &self.clock) {
            Ok(s) => {
                self.update(|i| {
                    i.newest = StreamClock::advance(i.newest, s.received);
                    i.latest.object = Some(s);
                });
                if self.shape.is_some() {
                    self.shape_contacts(&s);
                }
            }
            Err(e) => self.rejects.reject("object state", &e),
        }
    }

    /// `--shape-contacts`: the contact of every fingertip on the object at its new pose
    /// (the latest fresh fingertips), stored as that finger's contact message.
    fn shape_contacts(&self, object: &ObjectSample) {
        let (Some(src), Some(rotation)) = (self.shape, object.orientation) else {
            return;
        };
        let pose = nalgebra::Isometry3::from_parts(object.position.into(), rotation);
        let tips = match self.inputs.lock() {
            Ok(i) => i.latest.fingertips,
            Err(_) => return,
        };
        let fresh = |t: StreamTime| object.received.saturating_sub(t) <= src.fresh;
        let Some((tips, at)) = tips.filter(|(_, t)| fresh(*t)) else {
            return;
        };
        let samples = handsync_hand::Finger::ALL.map(|f| {
            let radius = self.hand.fingertip_capsule(f).radius;
            let contact =
                src.shape
                    .fingertip_contact(&pose, &tips[f.index()], radius, src.tolerance);
            ContactSample {
                contact: contact.map(|c| ContactReading {
                    point: Some(c.point),
                    normal: c.normal,
                    tangents: None,
                }),
                received: at.max(object.received),
            }
        });
        self.update(|i| {
            for (slot, s) in i.latest.contacts.iter_mut().zip(samples) {
                *slot = Some(s);
            }
            i.last_contact_message = Some(Instant::now());
            i.new_contacts = true;
        });
        self.wake.notify_one();
    }

    pub fn on_task_goal(&self, m: pb::TaskGoal) {
        match goal_sample(&m) {
            Ok(g) => self.update(|i| i.latest.goal = Some(g)),
            Err(e) => self.rejects.reject("task goal", &e),
        }
    }
}

fn contact_sample(
    m: &pb::ContactFrame,
    key: &str,
    clock: &StreamClock,
) -> Result<(usize, ContactSample), InputError> {
    let finger = pb::Finger::named(m.finger)
        .ok_or_else(|| InputError::Invalid(format!("finger {} is not a finger", m.finger)))?;
    let from_key = key.rsplit('/').next().and_then(parse_finger);
    if from_key != Some(finger) {
        return Err(InputError::Invalid(format!(
            "message for finger {:?} on key {key}",
            finger
        )));
    }
    check_frame(&m.frame)?;
    let received = clock.time_of(m.header.as_ref())?;
    // validated now; a missing point comes from FK at the re-solve
    let contact = match wire::in_contact(m)? {
        true => Some(wire::contact_reading(m, "contact")?),
        false => None,
    };
    let index = finger.hand().map(|f| f.index()).unwrap_or(0);
    Ok((index, ContactSample { contact, received }))
}

fn object_sample(m: &pb::ObjectState, clock: &StreamClock) -> Result<ObjectSample, InputError> {
    check_frame(&m.frame)?;
    Ok(ObjectSample {
        position: wire::vector(&m.position, "object position")?,
        orientation: wire::rotation(&m.orientation, "object orientation")?,
        received: clock.time_of(m.header.as_ref())?,
    })
}

fn goal_sample(m: &pb::TaskGoal) -> Result<GoalSample, InputError> {
    let target_position = match &m.object_target_position {
        None => None,
        Some(_) => Some(wire::vector(
            &m.object_target_position,
            "object target position",
        )?),
    };
    let mut roles = [FingerRole::Contributing; 4];
    let mut detached_pairs = [None; 4];
    for a in &m.fingers {
        let f = pb::Finger::named(a.finger)
            .and_then(pb::Finger::hand)
            .ok_or_else(|| InputError::Invalid(format!("task goal names finger {}", a.finger)))?;
        let role = match pb::FingerRole::try_from(a.role) {
            Ok(pb::FingerRole::Detached) => FingerRole::Detached,
            Ok(pb::FingerRole::Idle) => FingerRole::Idle,
            _ => FingerRole::Contributing,
        };
        roles[f.index()] = role;
        if role == FingerRole::Detached
            && let (Some(x1), Some(x2)) = (a.x1.first(), a.x2.last())
        {
            detached_pairs[f.index()] = Some((
                wire::vector(&Some(*x1), "detached finger's x1")?,
                wire::vector(&Some(*x2), "detached finger's attractor")?,
            ));
        }
    }
    Ok(GoalSample {
        target_position,
        target_orientation: wire::rotation(
            &m.object_target_orientation,
            "object target orientation",
        )?,
        roles,
        detached_pairs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn contact(f: pb::Finger) -> pb::ContactFrame {
        pb::ContactFrame {
            finger: f as i32,
            status: pb::ContactStatus::InContact as i32,
            point: Some(pb::Vec3::default()),
            normal: Some(pb::Vec3 {
                x: 0.0,
                y: 0.0,
                z: 1.0,
            }),
            ..Default::default()
        }
    }

    #[test]
    fn contacts_are_checked_against_key_and_frame() {
        let s = Shared::wall();
        s.on_contact(contact(pb::Finger::Thumb), "handsync/left/contact/thumb");
        assert!(s.inputs.lock().unwrap().latest.contacts[3].is_some());
        s.on_contact(contact(pb::Finger::Thumb), "handsync/left/contact/index");
        let mut world = contact(pb::Finger::Index);
        world.frame = "world".into();
        s.on_contact(world, "handsync/left/debug/contact/index");
        let mut no_normal = contact(pb::Finger::Ring);
        no_normal.normal = None;
        s.on_contact(no_normal, "handsync/left/contact/ring");
        assert_eq!(s.rejects.count("contact frame"), 3);
        assert!(s.inputs.lock().unwrap().latest.contacts[0].is_none());
    }

    #[test]
    fn joint_state_gives_fingertips_and_goal_roles_map() {
        let s = Shared::wall();
        s.on_joint_state(pb::JointState {
            position: vec![0.0; 16],
            velocity: vec![0.0; 16],
            ..Default::default()
        });
        let tips = s.inputs.lock().unwrap().latest.fingertips.unwrap().0;
        let hand = HandModel::allegro_left();
        let q0 = SVector::<f64, 4>::zeros();
        assert_eq!(
            tips[3],
            hand.fingertip_position(handsync_hand::Finger::Thumb, &q0)
        );
        let point = |z: f64| pb::Vec3 { x: 0.0, y: 0.0, z };
        s.on_task_goal(pb::TaskGoal {
            fingers: vec![
                pb::FingerAttractors {
                    finger: pb::Finger::Ring as i32,
                    role: pb::FingerRole::Detached as i32,
                    ..Default::default()
                },
                pb::FingerAttractors {
                    finger: pb::Finger::Index as i32,
                    role: pb::FingerRole::Detached as i32,
                    x1: vec![point(0.01)],
                    x2: vec![point(0.02), point(0.03)],
                },
            ],
            ..Default::default()
        });
        let g = s.inputs.lock().unwrap().latest.goal.unwrap();
        assert_eq!(g.roles[2], FingerRole::Detached);
        assert_eq!(g.detached_pairs[2], None, "no attractors: nowhere to go");
        assert_eq!(
            g.detached_pairs[0],
            Some((Vector3::new(0.0, 0.0, 0.01), Vector3::new(0.0, 0.0, 0.03))),
            "the goal's first x1 and last x2"
        );
        s.on_object_state(pb::ObjectState {
            position: Some(pb::Vec3::default()),
            orientation: Some(pb::Quat::default()),
            ..Default::default()
        });
        assert_eq!(s.rejects.count("object state"), 1);
    }

    #[test]
    fn shape_contacts_come_from_the_cuboid_pose_and_the_fingertips() {
        let shape = crate::settings::known_shape("cuboid").expect("cuboid");
        let s = Shared::new(
            StreamClock::named("wall").expect("wall clock"),
            Some(ShapeSource {
                shape,
                tolerance: 0.002,
                fresh: std::time::Duration::from_secs(1),
            }),
        );
        let hand = HandModel::allegro_left();
        // A hand posture, and the cuboid placed so that the index's fingertip touches its
        // face: the site 12 mm (the fingertip radius) above the face centre.
        let q = SVector::<f64, 16>::from_fn(|k, _| [0.0, 0.6, 0.6, 0.6][k % 4]);
        let tip = hand.fingertip_position(
            handsync_hand::Finger::Index,
            &HandModel::finger_joints(&q, handsync_hand::Finger::Index),
        );
        s.on_joint_state(pb::JointState {
            position: q.iter().copied().collect(),
            velocity: vec![0.0; 16],
            ..Default::default()
        });
        let centre = tip - Vector3::new(0.0, 0.0, 0.012 + 0.025);
        s.on_object_state(pb::ObjectState {
            position: Some(pb::Vec3::from(&centre)),
            orientation: Some(pb::Quat {
                w: 1.0,
                x: 0.0,
                y: 0.0,
                z: 0.0,
            }),
            frame: PALM.into(),
            ..Default::default()
        });
        let i = s.inputs.lock().unwrap();
        let index = i.latest.contacts[0].as_ref().expect("index sample");
        let n = index
            .contact
            .expect("the index touches the face under it")
            .normal;
        assert!(
            (n - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-9,
            "n̂ into the cuboid"
        );
        assert!(i.new_contacts);
        assert_eq!(s.rejects.count("contact frame"), 0);
    }
}
