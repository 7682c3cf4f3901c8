//! The fingertip kinematics the controller needs, as a trait so that any model plugs in.
//!
//! Adapting handsync-hand's `HandModel` is one small impl per finger, e.g.
//! ```ignore
//! struct HandFinger { model: std::sync::Arc<HandModel>, finger: Finger }
//! impl FingerKinematics for HandFinger {
//!     fn position(&self, q: &JointVector) -> TaskVector { self.model.fingertip_position(self.finger, q) }
//!     fn jacobian(&self, q: &JointVector) -> FingerJacobian { self.model.fingertip_jacobian(self.finger, q) }
//!     fn joint_limits(&self) -> JointLimits { self.model.joint_limits(self.finger) }
//! }
//! ```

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
