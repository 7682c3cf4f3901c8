//! The hand model: four finger chains, joint limits and torque limits read from the MJCF.

use nalgebra::{Isometry3, SMatrix, SVector, Unit, Vector3};

use crate::chain::FingerChain;
use crate::error::HandError;
use crate::finger::Finger;
use crate::mjcf;

/// The project's Allegro left-hand model file, `models/hand/allegro_left.xml`, embedded.
pub const ALLEGRO_LEFT_MJCF: &str = include_str!("../../../models/hand/allegro_left.xml");

/// Number of fingers.
pub const NUM_FINGERS: usize = 4;
/// Joints per finger.
pub const JOINTS_PER_FINGER: usize = 4;
/// Joints (and torque motors) of the hand.
pub const NUM_JOINTS: usize = NUM_FINGERS * JOINTS_PER_FINGER;

/// The fingertip's collision capsule, in the fingertip (site) frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingertipCapsule {
    /// Centre of the capsule's segment.
    pub center: Vector3<f64>,
    /// Direction of the segment (MuJoCo capsules lie along their local z).
    pub axis: Unit<Vector3<f64>>,
    /// Radius (m).
    pub radius: f64,
    /// Half the segment's length (m).
    pub half_length: f64,
}

/// Kinematic model of the hand. Every pose, position and Jacobian is in the PALM body frame.
#[derive(Debug, Clone)]
pub struct HandModel {
    chains: [FingerChain; 4],
    joint_names: [[String; 4]; 4],
    limits: [[(f64, f64); 4]; 4],
    torque_ranges: [[(f64, f64); 4]; 4],
    capsules: [FingertipCapsule; 4],
}

impl HandModel {
    /// The embedded Allegro left hand ([`ALLEGRO_LEFT_MJCF`]).
    pub fn allegro_left() -> HandModel {
        // The embedded file is part of this crate and is parsed by the unit test
        // `embedded_model_parses`; failing here is a build defect, not bad input.
        Self::from_mjcf_str(ALLEGRO_LEFT_MJCF)
            .expect("embedded models/hand/allegro_left.xml must parse")
    }

    /// Build from MJCF text (conventions in the model file's header comment).
    pub fn from_mjcf_str(text: &str) -> Result<HandModel, HandError> {
        let [a, b, c, d] = mjcf::parse(text)?;
        let fingers = [a, b, c, d];
        Ok(HandModel {
            chains: fingers.clone().map(|f| f.chain),
            joint_names: fingers.clone().map(|f| f.joint_names),
            limits: fingers.clone().map(|f| f.limits),
            torque_ranges: fingers.clone().map(|f| f.torque_ranges),
            capsules: fingers.map(|f| f.capsule),
        })
    }

    /// Build from an MJCF file on disk.
    pub fn from_mjcf_file(path: impl AsRef<std::path::Path>) -> Result<HandModel, HandError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| HandError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_mjcf_str(&text)
    }

    /// The chain of one finger.
    pub fn chain(&self, finger: Finger) -> &FingerChain {
        &self.chains[finger.index()]
    }

    /// Fingertip site pose in the palm frame (forward kinematics).
    pub fn fingertip_pose(&self, finger: Finger, q: &SVector<f64, 4>) -> Isometry3<f64> {
        self.chains[finger.index()].fingertip_pose(q)
    }

    /// Fingertip site position in the palm frame.
    pub fn fingertip_position(&self, finger: Finger, q: &SVector<f64, 4>) -> Vector3<f64> {
        self.fingertip_pose(finger, q).translation.vector
    }

    /// Translational Jacobian ∂x_tip/∂q_finger (3×4) in the palm frame.
    pub fn fingertip_jacobian(&self, finger: Finger, q: &SVector<f64, 4>) -> SMatrix<f64, 3, 4> {
        self.chains[finger.index()].fingertip_pose_and_jacobian(q).1
    }

    /// Pose and Jacobian in one pass.
    pub fn fingertip_pose_and_jacobian(
        &self,
        finger: Finger,
        q: &SVector<f64, 4>,
    ) -> (Isometry3<f64>, SMatrix<f64, 3, 4>) {
        self.chains[finger.index()].fingertip_pose_and_jacobian(q)
    }

    /// Joint ranges (lower, upper) in radians.
    pub fn joint_limits(&self, finger: Finger) -> [(f64, f64); 4] {
        self.limits[finger.index()]
    }

    /// Symmetric torque limit |τ| ≤ limit (N·m): the tighter side of each motor's control range.
    pub fn torque_limit(&self, finger: Finger) -> [f64; 4] {
        self.torque_ranges[finger.index()].map(|(lo, hi)| hi.min(-lo))
    }

    /// Motor torque ranges (lower, upper) in N·m.
    pub fn torque_range(&self, finger: Finger) -> [(f64, f64); 4] {
        self.torque_ranges[finger.index()]
    }

    /// MJCF joint names of a finger, proximal to distal.
    pub fn joint_names(&self, finger: Finger) -> [&str; 4] {
        let names = &self.joint_names[finger.index()];
        [
            names[0].as_str(),
            names[1].as_str(),
            names[2].as_str(),
            names[3].as_str(),
        ]
    }

    /// The fingertip's collision capsule in the fingertip frame (where the BioTac sits).
    pub fn fingertip_capsule(&self, finger: Finger) -> FingertipCapsule {
        self.capsules[finger.index()]
    }

    /// The four joints of `finger` out of the 16-joint hand vector (model order).
    pub fn finger_joints(q: &SVector<f64, NUM_JOINTS>, finger: Finger) -> SVector<f64, 4> {
        q.fixed_rows::<4>(JOINTS_PER_FINGER * finger.index())
            .into_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_model_parses() {
        let model = HandModel::from_mjcf_str(ALLEGRO_LEFT_MJCF);
        assert!(model.is_ok(), "{:?}", model.err());
    }
}
