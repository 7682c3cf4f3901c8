//! Where the loop's plans come from: grasp plans and task goals from the bus, and the
//! built-in approach ([`approach_plan`]) until either arrives. The service runs the feed on
//! the bus side (zenoh's callback threads, in front of the plan slot's writer); the loop only
//! reads the plan it is handed and steps. A plan is a plan wherever it comes from.

use crate::error::ControllerError;
use crate::kinematics::FingerKinematics;
use crate::types::{FINGERS, JOINTS_PER_FINGER as NJ, JointVector, TaskVector};

use super::approach::approach_plan;
use super::samples::{ObjectSample, PlanInput, PlanSource, StateSample};
use crate::coordination::coupled_ds::FingerRole;

/// The plans handed to the loop, from the latest joint state, object position and bus plan.
pub struct PlanFeed<K> {
    kinematics: [K; FINGERS],
    approach_depth: f64,
    state: StateSample,
    object: ObjectSample,
    /// The last plan handed to the loop.
    last: Option<PlanInput>,
}

impl<K: FingerKinematics> PlanFeed<K> {
    /// A feed whose built-in approach puts x⁽²⁾ `approach_depth` inside the object (m), with
    /// the hand's forward kinematics (the fingertips at start are x⁽¹⁾).
    pub fn new(kinematics: [K; FINGERS], approach_depth: f64) -> Result<Self, ControllerError> {
        crate::error::ensure_positive(approach_depth, "approach depth")?;
        Ok(Self {
            kinematics,
            approach_depth,
            state: StateSample::NONE,
            object: ObjectSample::default(),
            last: None,
        })
    }

    /// A new joint state: the built-in approach plan when it is due (no plan yet, the object
    /// known), an error when it cannot be built from this state.
    pub fn on_state(&mut self, state: &StateSample) -> Result<Option<PlanInput>, ControllerError> {
        self.set_state(state);
        self.approach_if_due()
    }

    /// Records the latest joint state only (where the fingers are now, for
    /// [`PlanFeed::on_plan`]); ignored when it is older than the one recorded.
    pub fn set_state(&mut self, state: &StateSample) {
        if state.is_some() && state.sequence >= self.state.sequence {
            self.state = *state;
        }
    }

    /// A new object position: as [`PlanFeed::on_state`].
    pub fn on_object(
        &mut self,
        object: &ObjectSample,
    ) -> Result<Option<PlanInput>, ControllerError> {
        self.object = *object;
        self.approach_if_due()
    }

    /// A plan from the bus, as the loop is to run it. With [`PlanInput::keep_absent`] (and a
    /// plan already running), each finger the plan leaves out ([`FingerRole::Inactive`]: not
    /// in contact when the grasp was solved) approaches the object again, uncoupled: its pair
    /// is the built-in approach's from where it is now, or, without a joint state and object
    /// position, the pair it had (first x⁽¹⁾ and last x⁽²⁾ of the last plan).
    pub fn on_plan(&mut self, plan: &PlanInput) -> PlanInput {
        let mut out = *plan;
        out.source = PlanSource::Bus;
        if plan.keep_absent
            && let Some(last) = self.last
        {
            let approach = if self.object.valid && self.state.is_some() {
                self.approach().ok()
            } else {
                None
            };
            let n = out.count;
            for i in 0..FINGERS {
                if out.roles[i] != FingerRole::Inactive {
                    continue;
                }
                let (x1, x2) = match &approach {
                    Some(a) => (a.waypoints[0][i], a.waypoints[1][i]),
                    None => (last.waypoints[0][i], last.waypoints[last.count - 1][i]),
                };
                out.waypoints[0][i] = x1;
                for w in &mut out.waypoints[1..n] {
                    w[i] = x2;
                }
                out.roles[i] = FingerRole::Independent;
            }
        }
        self.last = Some(out);
        out
    }

    /// The last plan handed to the loop.
    pub fn last(&self) -> Option<&PlanInput> {
        self.last.as_ref()
    }

    fn approach_if_due(&mut self) -> Result<Option<PlanInput>, ControllerError> {
        if self.last.is_some() || !self.object.valid || !self.state.is_some() {
            return Ok(None);
        }
        let plan = self.approach()?;
        self.last = Some(plan);
        Ok(Some(plan))
    }

    /// The built-in approach from the fingertips now to the object now.
    fn approach(&self) -> Result<PlanInput, ControllerError> {
        let tips: [TaskVector; FINGERS] = std::array::from_fn(|i| {
            let q = JointVector::from_column_slice(&self.state.q[i * NJ..(i + 1) * NJ]);
            self.kinematics[i].position(&q)
        });
        approach_plan(u64::MAX, &tips, &self.object.position, self.approach_depth)
    }
}
