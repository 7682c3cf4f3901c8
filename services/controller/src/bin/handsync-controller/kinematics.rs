//! handsync-hand's Allegro model as the controller's [`FingerKinematics`] (palm frame).

use std::sync::Arc;

use handsync_controller::{FingerJacobian, FingerKinematics, JointLimits, JointVector, TaskVector};
use handsync_hand::{Finger, HandModel};

/// One finger of the hand model.
pub struct HandFinger {
    model: Arc<HandModel>,
    finger: Finger,
}

impl HandFinger {
    /// The four fingers in controller order (ff, mf, rf, th).
    pub fn all(model: Arc<HandModel>) -> [HandFinger; 4] {
        Finger::ALL.map(|finger| HandFinger {
            model: model.clone(),
            finger,
        })
    }
}

impl FingerKinematics for HandFinger {
    fn position(&self, q: &JointVector) -> TaskVector {
        self.model.fingertip_position(self.finger, q)
    }
    fn jacobian(&self, q: &JointVector) -> FingerJacobian {
        self.model.fingertip_jacobian(self.finger, q)
    }
    fn joint_limits(&self) -> JointLimits {
        self.model.joint_limits(self.finger)
    }
}
