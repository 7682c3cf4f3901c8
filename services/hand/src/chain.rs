//! One finger as a serial chain of four hinge joints: fingertip forward kinematics and the
//! translational Jacobian, both in the palm frame, fixed-size and allocation-free.
//!
//! The composition follows MuJoCo's body/joint convention exactly (so the results match
//! `mj_kinematics` / `mj_jacSite`): a body frame is its parent's frame times the body's fixed
//! `pos`/`quat`; a hinge rotates that frame about `axis` through the joint's `pos`.

use nalgebra::{Isometry3, SMatrix, SVector, Translation3, Unit, UnitQuaternion, Vector3};

/// A hinge joint: the point `origin` on its axis and the unit `axis`, both in its body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointAxis {
    /// A point on the axis (body frame, m).
    pub origin: Vector3<f64>,
    /// The axis' direction (body frame).
    pub axis: Unit<Vector3<f64>>,
}

/// The kinematic chain palm → fingertip site of one finger.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerChain {
    /// Fixed transform from the previous joint's (rotated) body frame — the palm for joint 0 —
    /// to the body frame that carries joint `i` (products of the intermediate bodies' pos/quat).
    pub(crate) fixed: [Isometry3<f64>; 4],
    pub(crate) joints: [JointAxis; 4],
    /// Fixed transform from the last joint's body frame to the fingertip site frame.
    pub(crate) tip: Isometry3<f64>,
}

impl FingerChain {
    /// Joint axes in their body frames.
    pub fn joints(&self) -> &[JointAxis; 4] {
        &self.joints
    }

    /// Pose of each joint's body frame after its rotation, and the tip pose, in the palm frame.
    #[inline]
    fn walk(
        &self,
        q: &SVector<f64, 4>,
        mut visit: impl FnMut(usize, &Isometry3<f64>, &JointAxis),
    ) -> Isometry3<f64> {
        let mut frame = Isometry3::identity();
        for i in 0..4 {
            frame *= self.fixed[i];
            let joint = &self.joints[i];
            visit(i, &frame, joint);
            let rotation = UnitQuaternion::from_axis_angle(&joint.axis, q[i]);
            let about_origin = Translation3::from(joint.origin)
                * Isometry3::from_parts(Translation3::identity(), rotation)
                * Translation3::from(-joint.origin);
            frame *= about_origin;
        }
        frame * self.tip
    }

    /// Fingertip site pose in the palm frame.
    pub fn fingertip_pose(&self, q: &SVector<f64, 4>) -> Isometry3<f64> {
        self.walk(q, |_, _, _| {})
    }

    /// Fingertip pose and translational Jacobian `∂p_tip/∂q` (3×4), palm frame.
    pub fn fingertip_pose_and_jacobian(
        &self,
        q: &SVector<f64, 4>,
    ) -> (Isometry3<f64>, SMatrix<f64, 3, 4>) {
        let mut axes = [Vector3::zeros(); 4];
        let mut origins = [Vector3::zeros(); 4];
        let tip = self.walk(q, |i, frame, joint| {
            // The rotation about the joint leaves the axis and its origin unchanged, so the
            // pre-rotation frame gives them in the palm frame.
            axes[i] = frame.rotation * joint.axis.into_inner();
            origins[i] = frame.transform_point(&joint.origin.into()).coords;
        });
        let p = tip.translation.vector;
        let mut jac = SMatrix::<f64, 3, 4>::zeros();
        for i in 0..4 {
            jac.set_column(i, &axes[i].cross(&(p - origins[i])));
        }
        (tip, jac)
    }
}
