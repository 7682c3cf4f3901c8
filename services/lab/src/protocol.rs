//! What each experiment is: its objects, its tasks, and the schedule of a trial in simulated
//! seconds.
//!
//! A trial, both experiments: the sim holds the object in front of the palm (as if handed
//! over) until `release_after` simulated seconds after the controller's first ACTIVE command
//! and then until every fingertip touches it (at most `grip_wait` more); the controller's
//! approach closes the fingers and the grasp service's force-closure plans (Eq. 15, Eq. 16)
//! take over. `settle_s` after the release the object's pose in the hand frame is the
//! reference, and the experiment's motion starts:
//! * wrist rotation (Section VII-B): the wrist turns 90° clockwise (a minimum-jerk
//!   `WristProfile` of `rotation_s`) and holds for `hold_s`;
//! * in-hand manipulation (Section VII-C): a `TaskGoal` carries the target object pose
//!   (reference moved by the task) and the grasp service moves the attractors by Eq. 17,
//!   the controller tracks them through the coupled DS of Eq. 9, for `manipulate_s`.

use std::f64::consts::PI;
use std::fmt;

use crate::error::LabError;

/// The two experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Experiment {
    /// Table I and Fig 12: grasp adaptation during a 90° clockwise wrist rotation.
    WristRotation,
    /// Table II and Fig 15: 20 mm translation, 30° and 45° rotation in hand.
    InHand,
}

impl Experiment {
    /// Both experiments, wrist rotation first.
    pub const ALL: [Experiment; 2] = [Experiment::WristRotation, Experiment::InHand];

    /// Its command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Experiment::WristRotation => "wrist-rotation",
            Experiment::InHand => "in-hand",
        }
    }

    /// The experiment of a command-line name.
    pub fn parse(name: &str) -> Result<Experiment, LabError> {
        Experiment::ALL
            .into_iter()
            .find(|e| e.name() == name)
            .ok_or_else(|| unknown("experiment", name, Experiment::ALL.map(|e| e.name())))
    }

    /// The objects run by default: the paper's four (Fig 10), plus the half-full glass (Fig 1)
    /// in the wrist rotation.
    pub fn default_objects(self) -> Vec<LabObject> {
        match self {
            Experiment::WristRotation => LabObject::ALL.to_vec(),
            Experiment::InHand => LabObject::PAPER.to_vec(),
        }
    }

    /// The tasks of one object: one for the wrist rotation, three in hand.
    pub fn tasks(self) -> Vec<Option<InHandTask>> {
        match self {
            Experiment::WristRotation => vec![None],
            Experiment::InHand => InHandTask::ALL.map(Some).to_vec(),
        }
    }
}

impl fmt::Display for Experiment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The objects of Fig 10 and the glass of Fig 1, by the sim's scene names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum LabObject {
    /// The cuboid (Fig 10).
    Cuboid,
    /// The tumbler filled with rice (Fig 10).
    Tumbler,
    /// The baseball (Fig 10).
    Baseball,
    /// The annulus ring (Fig 10).
    Ring,
    /// The half-full glass (Fig 1).
    Glass,
}

impl LabObject {
    /// Table I's order, then the glass.
    pub const ALL: [LabObject; 5] = [
        LabObject::Cuboid,
        LabObject::Tumbler,
        LabObject::Baseball,
        LabObject::Ring,
        LabObject::Glass,
    ];
    /// The four objects of Fig 10.
    pub const PAPER: [LabObject; 4] = [
        LabObject::Cuboid,
        LabObject::Tumbler,
        LabObject::Baseball,
        LabObject::Ring,
    ];

    /// The sim's `--scene`.
    pub fn scene(self) -> &'static str {
        match self {
            LabObject::Cuboid => "cuboid",
            LabObject::Tumbler => "tumbler",
            LabObject::Baseball => "baseball",
            LabObject::Ring => "ring",
            LabObject::Glass => "glass",
        }
    }

    /// The paper's name (Table I, Fig 10).
    pub fn label(self) -> &'static str {
        match self {
            LabObject::Cuboid => "Cuboid",
            LabObject::Tumbler => "Tumbler (rice)",
            LabObject::Baseball => "Baseball",
            LabObject::Ring => "Annulus ring",
            LabObject::Glass => "Glass (half full)",
        }
    }

    /// The object of a scene name.
    pub fn parse(name: &str) -> Result<LabObject, LabError> {
        LabObject::ALL
            .into_iter()
            .find(|o| o.scene() == name)
            .ok_or_else(|| unknown("object", name, LabObject::ALL.map(|o| o.scene())))
    }

    /// A comma-separated list (`cuboid,ring`).
    pub fn parse_list(list: &str) -> Result<Vec<LabObject>, LabError> {
        list.split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(LabObject::parse)
            .collect()
    }
}

/// The low-level controller of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Controller {
    /// The coupled DS with the adaptive joint-space controller (Eq. 11–14).
    Adaptive,
    /// The impedance baseline of Section VII-A2.
    PassiveDs,
}

impl Controller {
    /// Both controllers, adaptive first.
    pub const ALL: [Controller; 2] = [Controller::Adaptive, Controller::PassiveDs];

    /// `handsync-controller --controller`.
    pub fn name(self) -> &'static str {
        match self {
            Controller::Adaptive => "adaptive",
            Controller::PassiveDs => "passive-ds",
        }
    }

    /// The controller of a command-line name.
    pub fn parse(name: &str) -> Result<Controller, LabError> {
        Controller::ALL
            .into_iter()
            .find(|c| c.name() == name)
            .ok_or_else(|| unknown("controller", name, Controller::ALL.map(|c| c.name())))
    }
}

/// The in-hand tasks of Table II. Motions are in the hand (palm) frame, relative to the
/// object's pose when the motion starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum InHandTask {
    /// 20 mm along [`TRANSLATION_AXIS`].
    Translate20mm,
    /// 30° about [`ROTATION_AXIS`].
    Rotate30,
    /// 45° about [`ROTATION_AXIS`].
    Rotate45,
}

/// Default direction of the 20 mm translation, palm axes: along the palm's y (across the
/// fingers).
pub const TRANSLATION_AXIS: [f64; 3] = [0.0, 1.0, 0.0];
/// Default axis of the in-hand rotations, palm axes: the palm normal x, the line along which
/// the thumb opposes the fingers.
pub const ROTATION_AXIS: [f64; 3] = [1.0, 0.0, 0.0];

/// The name of a signed palm axis (`+y`, `-x`, …), or its components when it is none.
pub fn palm_axis_name(axis: &[f64; 3]) -> String {
    for (i, n) in ["x", "y", "z"].iter().enumerate() {
        if (axis[i].abs() - 1.0).abs() < 1e-9 {
            return format!("{}{n}", if axis[i] > 0.0 { "+" } else { "-" });
        }
    }
    format!("({:.3}, {:.3}, {:.3})", axis[0], axis[1], axis[2])
}

/// A signed palm axis from its name: `x`, `-x`, `y`, `-y`, `z`, `-z`.
pub fn palm_axis(name: &str) -> Result<[f64; 3], LabError> {
    let (sign, axis) = match name.strip_prefix('-') {
        Some(a) => (-1.0, a),
        None => (1.0, name.strip_prefix('+').unwrap_or(name)),
    };
    let i = ["x", "y", "z"]
        .iter()
        .position(|a| *a == axis)
        .ok_or_else(|| unknown("palm axis", name, ["x", "-x", "y", "-y", "z", "-z"]))?;
    let mut v = [0.0; 3];
    v[i] = sign;
    Ok(v)
}

/// The commanded motion of an in-hand task.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion {
    /// Displacement (m) along a unit axis.
    Translation {
        /// Unit axis, palm frame.
        axis: [f64; 3],
        /// Distance (m).
        distance: f64,
    },
    /// Rotation (rad) about a unit axis.
    Rotation {
        /// Unit axis, palm frame.
        axis: [f64; 3],
        /// Angle (rad).
        angle: f64,
    },
}

impl InHandTask {
    /// Table II's order.
    pub const ALL: [InHandTask; 3] = [
        InHandTask::Translate20mm,
        InHandTask::Rotate30,
        InHandTask::Rotate45,
    ];

    /// Its command-line name.
    pub fn name(self) -> &'static str {
        match self {
            InHandTask::Translate20mm => "translate-20mm",
            InHandTask::Rotate30 => "rotate-30deg",
            InHandTask::Rotate45 => "rotate-45deg",
        }
    }

    /// Table II's heading.
    pub fn label(self) -> &'static str {
        match self {
            InHandTask::Translate20mm => "20 mm",
            InHandTask::Rotate30 => "30°",
            InHandTask::Rotate45 => "45°",
        }
    }

    /// The commanded motion, relative to the object's pose when it starts, along or about
    /// the protocol's axes.
    pub fn motion(self, protocol: &Protocol) -> Motion {
        match self {
            InHandTask::Translate20mm => Motion::Translation {
                axis: protocol.translation_axis,
                distance: 0.020,
            },
            InHandTask::Rotate30 => Motion::Rotation {
                axis: protocol.rotation_axis,
                angle: PI / 6.0,
            },
            InHandTask::Rotate45 => Motion::Rotation {
                axis: protocol.rotation_axis,
                angle: PI / 4.0,
            },
        }
    }

    /// The task of a command-line name.
    pub fn parse(name: &str) -> Result<InHandTask, LabError> {
        InHandTask::ALL
            .into_iter()
            .find(|t| t.name() == name)
            .ok_or_else(|| unknown("task", name, InHandTask::ALL.map(|t| t.name())))
    }
}

/// The schedule of a trial, simulated seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Protocol {
    /// Nominal hand-over time after the first ACTIVE command (the sim's `--release-after`);
    /// each replicate varies it ([`crate::Variation`]).
    pub release_after: f64,
    /// The sim's `--grip-wait`.
    pub grip_wait: f64,
    /// From the release to the reference pose and the start of the motion.
    pub settle_s: f64,
    /// Wrist rotation: the minimum-jerk profile's duration and target (rad, −π/2 = 90°
    /// clockwise).
    pub rotation_s: f64,
    /// Wrist rotation: the profile's target wrist angle (rad).
    pub wrist_target: f64,
    /// Wrist rotation: held at the end of the rotation.
    pub hold_s: f64,
    /// In hand: from the task goal to the end of the trial.
    pub manipulate_s: f64,
    /// In hand: the steady-state window at the end of the manipulation.
    pub steady_window_s: f64,
    /// In hand: the grasp service's `--object-gain` (1/s), the linear DS of the desired
    /// object velocity ζ̇_o^d in Eq. 17.
    pub object_gain: f64,
    /// In hand: δ of Eq. 17 (the grasp service's `--delta`, s): the attractors lead the
    /// contacts by G_iᵀ ζ̇_o^d δ.
    pub delta_s: f64,
    /// In hand: the unit direction of the translation, palm frame.
    pub translation_axis: [f64; 3],
    /// In hand: the unit axis of the rotations, palm frame (right-handed).
    pub rotation_axis: [f64; 3],
}

impl Protocol {
    /// The full runs.
    pub fn full() -> Protocol {
        Protocol {
            release_after: 3.0,
            grip_wait: 3.0,
            settle_s: 1.0,
            rotation_s: 2.0,
            wrist_target: -PI / 2.0,
            hold_s: 1.0,
            manipulate_s: 3.0,
            steady_window_s: 0.5,
            object_gain: 2.0,
            delta_s: 3.0,
            translation_axis: TRANSLATION_AXIS,
            rotation_axis: ROTATION_AXIS,
        }
    }

    /// The smoke form of the tests: same steps, shorter.
    pub fn smoke() -> Protocol {
        Protocol {
            release_after: 2.5,
            grip_wait: 2.0,
            settle_s: 0.5,
            rotation_s: 1.0,
            hold_s: 0.3,
            manipulate_s: 1.0,
            steady_window_s: 0.3,
            ..Protocol::full()
        }
    }

    /// Length of the motion phase (after the reference) of `experiment`.
    pub fn motion_s(&self, experiment: Experiment) -> f64 {
        match experiment {
            Experiment::WristRotation => self.rotation_s + self.hold_s,
            Experiment::InHand => self.manipulate_s,
        }
    }

    /// An error if a time is negative or not finite, the steady window outlasts the
    /// manipulation, or the rotation takes no time.
    pub fn check(&self) -> Result<(), LabError> {
        let all = [
            self.release_after,
            self.grip_wait,
            self.settle_s,
            self.rotation_s,
            self.hold_s,
            self.manipulate_s,
            self.steady_window_s,
            self.object_gain,
            self.delta_s,
        ];
        if all.iter().any(|v| !v.is_finite() || *v < 0.0) {
            return Err(LabError::Invalid(format!(
                "protocol times must be finite and ≥ 0: {self:?}"
            )));
        }
        let unit = |a: &[f64; 3]| (a.iter().map(|v| v * v).sum::<f64>().sqrt() - 1.0).abs() < 1e-9;
        if !unit(&self.translation_axis) || !unit(&self.rotation_axis) {
            return Err(LabError::Invalid(format!(
                "the in-hand axes must be unit vectors: translation {:?}, rotation {:?}",
                self.translation_axis, self.rotation_axis
            )));
        }
        if self.steady_window_s > self.manipulate_s || self.rotation_s <= 0.0 {
            return Err(LabError::Invalid(
                "the steady-state window must fit in the manipulation, the rotation take time"
                    .into(),
            ));
        }
        Ok(())
    }
}

fn unknown<const N: usize>(what: &'static str, name: &str, expected: [&str; N]) -> LabError {
    LabError::Unknown {
        what,
        name: name.to_string(),
        expected: expected.join(", "),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for e in Experiment::ALL {
            assert_eq!(Experiment::parse(e.name()).unwrap(), e);
        }
        for o in LabObject::ALL {
            assert_eq!(LabObject::parse(o.scene()).unwrap(), o);
        }
        for t in InHandTask::ALL {
            assert_eq!(InHandTask::parse(t.name()).unwrap(), t);
        }
        for c in Controller::ALL {
            assert_eq!(Controller::parse(c.name()).unwrap(), c);
        }
        assert!(LabObject::parse("teapot").is_err());
        assert_eq!(
            LabObject::parse_list("cuboid, ring").unwrap(),
            vec![LabObject::Cuboid, LabObject::Ring]
        );
    }

    #[test]
    fn protocols_are_valid_and_the_smoke_one_is_shorter() {
        Protocol::full().check().unwrap();
        Protocol::smoke().check().unwrap();
        for e in Experiment::ALL {
            assert!(Protocol::smoke().motion_s(e) < Protocol::full().motion_s(e));
        }
        let bad = Protocol {
            steady_window_s: 10.0,
            ..Protocol::full()
        };
        assert!(bad.check().is_err());
        let skew = Protocol {
            translation_axis: [0.0, 0.5, 0.0],
            ..Protocol::full()
        };
        assert!(skew.check().is_err(), "a non-unit axis is refused");
    }

    #[test]
    fn palm_axes_by_name() {
        assert_eq!(palm_axis("y").unwrap(), [0.0, 1.0, 0.0]);
        assert_eq!(palm_axis("-y").unwrap(), [0.0, -1.0, 0.0]);
        assert_eq!(palm_axis("+x").unwrap(), [1.0, 0.0, 0.0]);
        assert_eq!(palm_axis("-z").unwrap(), [0.0, 0.0, -1.0]);
        assert!(palm_axis("w").is_err());
        assert!(palm_axis("--y").is_err());
        for n in ["+x", "-x", "+y", "-y", "+z", "-z"] {
            assert_eq!(palm_axis_name(&palm_axis(n).unwrap()), n);
        }
        let m = InHandTask::Translate20mm.motion(&Protocol {
            translation_axis: [0.0, -1.0, 0.0],
            ..Protocol::full()
        });
        assert_eq!(
            m,
            Motion::Translation {
                axis: [0.0, -1.0, 0.0],
                distance: 0.020
            }
        );
    }
}
