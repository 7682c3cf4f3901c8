//! SYNTHETIC test kinematics: a spatial 4-joint chain shaped like one Allegro finger (not the
//! Allegro model). Joint 0 rotates about z (abduction), joints 1–3 about the rotated y axis
//! (flexion); links along the rotated x axis with lengths `LINKS`; base at `base`.

#![allow(dead_code)]

use handsync_controller::{FingerJacobian, FingerKinematics, JointLimits, JointVector, TaskVector};

/// Base offset, proximal, medial, distal-to-tip lengths (m).
pub const LINKS: [f64; 4] = [0.0164, 0.054, 0.0384, 0.0267];

#[derive(Debug, Clone, Copy)]
pub struct SpatialChain {
    pub base: TaskVector,
}

impl SpatialChain {
    pub fn new(base: TaskVector) -> Self {
        Self { base }
    }

    /// Four chains side by side (y offsets like the Allegro's fingers).
    pub fn hand() -> [SpatialChain; 4] {
        [
            SpatialChain::new(TaskVector::new(0.0, -0.0435, 0.0)),
            SpatialChain::new(TaskVector::new(0.0, 0.0, 0.0)),
            SpatialChain::new(TaskVector::new(0.0, 0.0435, 0.0)),
            SpatialChain::new(TaskVector::new(-0.02, -0.02, -0.04)),
        ]
    }
}

fn planar(q: &JointVector) -> (f64, f64, [f64; 3], [f64; 3]) {
    // rho: distance in the rotated plane, h: height; partial derivatives w.r.t. q1..q3.
    let s1 = q[1];
    let s2 = q[1] + q[2];
    let s3 = q[1] + q[2] + q[3];
    let (l0, l1, l2, l3) = (LINKS[0], LINKS[1], LINKS[2], LINKS[3]);
    let rho = l0 + l1 * s1.cos() + l2 * s2.cos() + l3 * s3.cos();
    let h = -(l1 * s1.sin() + l2 * s2.sin() + l3 * s3.sin());
    let d_rho = [
        -(l1 * s1.sin() + l2 * s2.sin() + l3 * s3.sin()),
        -(l2 * s2.sin() + l3 * s3.sin()),
        -(l3 * s3.sin()),
    ];
    let d_h = [
        -(l1 * s1.cos() + l2 * s2.cos() + l3 * s3.cos()),
        -(l2 * s2.cos() + l3 * s3.cos()),
        -(l3 * s3.cos()),
    ];
    (rho, h, d_rho, d_h)
}

impl FingerKinematics for SpatialChain {
    fn position(&self, q: &JointVector) -> TaskVector {
        let (rho, h, _, _) = planar(q);
        self.base + TaskVector::new(rho * q[0].cos(), rho * q[0].sin(), h)
    }

    fn jacobian(&self, q: &JointVector) -> FingerJacobian {
        let (rho, _, d_rho, d_h) = planar(q);
        let (c, s) = (q[0].cos(), q[0].sin());
        let mut j = FingerJacobian::zeros();
        j[(0, 0)] = -rho * s;
        j[(1, 0)] = rho * c;
        for k in 0..3 {
            j[(0, k + 1)] = d_rho[k] * c;
            j[(1, k + 1)] = d_rho[k] * s;
            j[(2, k + 1)] = d_h[k];
        }
        j
    }

    fn joint_limits(&self) -> JointLimits {
        [
            (-0.47, 0.47),
            (-0.196, 1.61),
            (-0.174, 1.709),
            (-0.227, 1.618),
        ]
    }
}
