//! A grasp judged from the bus as `handsync demo` and the compose test judge it: the wrist
//! rotation's criteria (`GraspCriteria::wrist_rotation`), the reference being the first object
//! pose with every fingertip on it (when the sim lets go of the object it handed over), then
//! held or dropped and the in-hand displacement from there.

use handsync_proto::v1 as pb;

use super::Observer;
use crate::{GraspCriteria, GraspJudge};

/// The hand-over grasp of the sim's object, judged as it goes.
#[derive(Debug)]
pub struct HandOverGrasp {
    observer: Observer,
    /// The judge, fed from the reference on.
    pub judge: GraspJudge,
    /// Simulated time of the reference (s).
    pub reference_t: Option<f64>,
}

impl Default for HandOverGrasp {
    fn default() -> Self {
        HandOverGrasp {
            observer: Observer::default(),
            judge: GraspJudge::new(GraspCriteria::wrist_rotation()),
            reference_t: None,
        }
    }
}

impl HandOverGrasp {
    /// An object state from the sim.
    pub fn object(&mut self, m: &pb::ObjectState) {
        let Some(mut s) = self.observer.object(m) else {
            return;
        };
        let t0 = match self.reference_t {
            Some(t0) => t0,
            None if s.contacts == 4 => *self.reference_t.insert(s.t),
            None => return,
        };
        s.t -= t0;
        self.judge.feed(s);
    }

    /// A ground-truth contact from the sim (`debug/contact/*`).
    pub fn contact(&mut self, c: &pb::ContactFrame) {
        self.observer.contact(c);
    }

    /// Held so far: the sim let go with every fingertip on it, the judge has not seen it
    /// dropped, and it never moved as far as the criteria's in-hand displacement bound
    /// (15 mm) from where it was let go: a grasp already sliding out is not held.
    pub fn held(&self) -> bool {
        let bound = self
            .judge
            .criteria()
            .displacement_bound_m
            .unwrap_or(f64::INFINITY);
        self.judge.started() && self.judge.lost().is_none() && self.judge.max_displacement() < bound
    }
}
