//! The fingertip kinematics the controller needs, as a trait so that any model plugs in.
//!
//! [`HandFinger`] adapts handsync-hand's Allegro [`HandModel`] to it.

use std::sync::Arc;

use handsync_hand::{Finger, HandModel};

use crate::types::{FingerJacobian, JointLimits, JointVector, TaskVector};

/// Forward kinematics of one finger: fingertip position x(q) and Jacobian J(q) = ∂x/∂q in the
/// hand frame, and the joint limits. Called on the per-cycle path: implementations must not
/// allocate.
pub trait FingerKinematics {
    /// Fingertip position x(q), metres.
    fn position(&self, q: &JointVector) -> TaskVector;
    /// Translational Jacobian ∂x/∂q (3 × 4).
    fn jacobian(&self, q: &JointVector) -> FingerJacobian;
    /// Joint position limits (min, max), radians.
    fn joint_limits(&self) -> JointLimits;
}

impl<K: FingerKinematics + ?Sized> FingerKinematics for &K {
    fn position(&self, q: &JointVector) -> TaskVector {
        (**self).position(q)
    }
    fn jacobian(&self, q: &JointVector) -> FingerJacobian {
        (**self).jacobian(q)
    }
    fn joint_limits(&self) -> JointLimits {
        (**self).joint_limits()
    }
}

/// One finger of handsync-hand's model (palm frame): the service's kinematics.
#[derive(Clone)]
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
