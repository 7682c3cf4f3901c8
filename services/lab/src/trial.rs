//! What one trial records from the bus and what it comes to.

use nalgebra::{Isometry3, Quaternion, UnitQuaternion, Vector3};

use crate::criteria::Verdict;
use crate::protocol::{Controller, Experiment, InHandTask, LabObject};
use crate::variation::Variation;

/// The object's pose in the hand (palm) frame at one simulated time, and how many
/// fingertips touched it (ground-truth contacts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    /// Simulated seconds since the reference (the start of the motion); negative before.
    pub t: f64,
    /// Position (m), palm frame.
    pub position: [f64; 3],
    /// Orientation (w, x, y, z), palm frame.
    pub orientation: [f64; 4],
    /// Fingertips in contact with the object.
    pub contacts: u8,
    /// The thumb's fingertip among them (opposing the fingers).
    pub thumb: bool,
}

impl PoseSample {
    /// The orientation as a unit quaternion.
    pub fn rotation(&self) -> UnitQuaternion<f64> {
        unit_quaternion(self.orientation)
    }

    /// The pose (palm frame).
    pub fn pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(Vector3::from(self.position).into(), self.rotation())
    }
}

/// (w, x, y, z) as a unit quaternion (normalised).
pub fn unit_quaternion(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// One trial: what was run, what it measured, and the verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialResult {
    /// The experiment.
    pub experiment: Experiment,
    /// The object.
    pub object: LabObject,
    /// The in-hand task (`None` for the wrist rotation).
    pub task: Option<InHandTask>,
    /// The low-level controller.
    pub controller: Controller,
    /// 1-based attempt of this object (and task) with this controller.
    pub attempt: u32,
    /// How this replicate varied.
    pub variation: Variation,
    /// How it ended.
    pub verdict: Verdict,
    /// Largest in-hand displacement of the object from the reference over the motion (m).
    pub max_displacement: f64,
    /// Displacement at the end (m).
    pub final_displacement: f64,
    /// In hand: steady-state tracking error in % of the commanded motion (positive: short
    /// of the target); NaN for the wrist rotation or without a steady state.
    pub tracking_error_pct: f64,
    /// Force-closure plans the grasp service published.
    pub force_closure_plans: u64,
    /// Bus messages counted and dropped (undecodable or invalid).
    pub dropped_messages: u64,
    /// Wall-clock seconds of the trial, start-up to stop.
    pub wall_s: f64,
    /// Displacement from the reference over the motion: (t, m), downsampled.
    pub displacement: Vec<(f64, f64)>,
    /// In hand: the tracking-error profile (t, % of the commanded motion), downsampled.
    pub error_profile: Vec<(f64, f64)>,
}

impl TrialResult {
    /// A trial that measured nothing (yet): `verdict`, NaN measures, no samples.
    pub fn unmeasured(
        experiment: Experiment,
        (object, task, controller): (LabObject, Option<InHandTask>, Controller),
        attempt: u32,
        variation: Variation,
        verdict: Verdict,
    ) -> TrialResult {
        TrialResult {
            experiment,
            object,
            task,
            controller,
            attempt,
            variation,
            verdict,
            max_displacement: f64::NAN,
            final_displacement: f64::NAN,
            tracking_error_pct: f64::NAN,
            force_closure_plans: 0,
            dropped_messages: 0,
            wall_s: 0.0,
            displacement: vec![],
            error_profile: vec![],
        }
    }

    /// Whether it succeeded (the object held).
    pub fn succeeded(&self) -> bool {
        self.verdict.is_success()
    }
}

/// The objects that `trials` ran, in Table I's order, once each.
pub fn objects_in(trials: &[TrialResult]) -> Vec<LabObject> {
    let mut o: Vec<LabObject> = trials.iter().map(|t| t.object).collect();
    o.sort();
    o.dedup();
    o
}
