//! Telemetry of one control cycle: plain arrays, `Copy`, readable without allocation.

use crate::regulation::RegulationStatus;
use crate::types::{FINGERS, JOINTS_PER_FINGER as NJ};

/// The values the service publishes (at ≥ 100 Hz) after a cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandTelemetry {
    /// Cycles stepped since `start`.
    pub cycle: u64,
    /// Whether the last output was the safe-stop law.
    pub safe_stop: bool,
    /// Index m of the plan's active segment during the last cycle.
    pub segment: usize,
    /// Joints clamped to their torque limit in the last cycle.
    pub saturated_joints: u16,
    /// Eq. 10: z^c.
    pub z_coupling: f64,
    /// Eq. 7: αᵢ.
    pub alpha: [f64; FINGERS],
    /// Algorithm 1 step 5: zᵢ.
    pub z: [f64; FINGERS],
    /// Fingertip positions xᵢ, m.
    pub x: [[f64; 3]; FINGERS],
    /// Eq. 6: ẋᵢ^d, m/s.
    pub x_dot_desired: [[f64; 3]; FINGERS],
    /// ‖xᵢ − xᵢ^d‖ with xᵢ^d of Eq. 3, m.
    pub task_error: [f64; FINGERS],
    /// Low-level tracking error (adaptive: ‖ζ − ζ^d‖; Passive-DS: ‖ẋ − ẋ^d‖).
    pub joint_tracking_error: [f64; FINGERS],
    /// Joint stiffness κ per finger (adaptive: ½(‖(Ψ_ζ)ⱼ‖ + ‖(Ψ_r)ⱼ‖)).
    pub stiffness: [[f64; NJ]; FINGERS],
    /// Per finger: joint-row updates the gain box clipped since start.
    pub box_projections: [u64; FINGERS],
    /// Per finger: joint-row gradient steps the anti-windup froze since start.
    pub windup_freezes: [u64; FINGERS],
    /// Which IK path produced r per finger.
    pub regulation: [RegulationStatus; FINGERS],
}
