//! The perturbations of Fig. 18 during finger gaiting, each in its own run of the
//! experiment (Section VII-D4): the thumb pushed, a pendulum of 20 % of the cuboid's mass
//! hanging from it, the object and the ring ("pinky") finger pushed.
//!
//! The paper gives no magnitudes or times; these are ours. The pendulum hangs from the start
//! of the execution to its end. The pushes come once per rolling task, [`AFTER_S`] into the
//! task's first rolling segment: a fingertip pulled [`FINGER_PULL_N`] away from the object's
//! centre for [`FINGER_PULL_S`]; with the ring finger, the object pushed [`OBJECT_PUSH_N`]
//! (about a third of the cuboid's weight) along the palm's y axis, across the fingers, for
//! [`OBJECT_PUSH_S`]. Forces are in the palm frame; the sim turns them into its world frame.

use nalgebra::Vector3;

use crate::error::LabError;
use crate::gaiting::Observation;

/// How far into a task's first rolling segment its push comes (s).
pub const AFTER_S: f64 = 0.5;
/// A pushed fingertip's force (N) and how long it lasts (s).
pub const FINGER_PULL_N: f64 = 0.5;
/// See [`FINGER_PULL_N`].
pub const FINGER_PULL_S: f64 = 0.3;
/// The object's push (N) and how long it lasts (s).
pub const OBJECT_PUSH_N: f64 = 0.3;
/// See [`OBJECT_PUSH_N`].
pub const OBJECT_PUSH_S: f64 = 0.5;
/// The pendulum's mass over the cuboid's (Fig. 18: 20 %).
pub const PENDULUM_MASS_FRACTION: f64 = 0.2;

/// Fingers in model order (index, middle, ring, thumb).
const RING: usize = 2;
const THUMB: usize = 3;

/// One run's perturbation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Perturbation {
    /// Table III as the paper ran it.
    None,
    /// Fig. 18 left: the thumb pushed.
    Thumb,
    /// Fig. 18 middle: a pendulum of 20 % of the cuboid's mass on a wire.
    Pendulum,
    /// Fig. 18 right: the object and the ring finger pushed.
    ObjectAndRing,
}

impl Perturbation {
    /// Every perturbation, unperturbed first.
    pub const ALL: [Perturbation; 4] = [
        Perturbation::None,
        Perturbation::Thumb,
        Perturbation::Pendulum,
        Perturbation::ObjectAndRing,
    ];

    /// The name on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Perturbation::None => "none",
            Perturbation::Thumb => "thumb",
            Perturbation::Pendulum => "pendulum",
            Perturbation::ObjectAndRing => "object-ring",
        }
    }

    /// From [`Perturbation::name`].
    pub fn named(name: &str) -> Result<Perturbation, LabError> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| {
                LabError::Invalid(format!(
                    "perturbation {name:?}: expected none, thumb, pendulum or object-ring"
                ))
            })
    }

    /// The stem of a replicate's files: `gaiting` unperturbed, else `gaiting-<name>`.
    pub fn file_stem(self) -> String {
        match self {
            Perturbation::None => "gaiting".into(),
            p => format!("gaiting-{}", p.name()),
        }
    }

    /// What Table III calls the condition.
    pub fn condition(self) -> &'static str {
        match self {
            Perturbation::None => "unperturbed",
            Perturbation::Thumb => "thumb pushed",
            Perturbation::Pendulum => "pendulum of 20 % of the mass",
            Perturbation::ObjectAndRing => "object and ring finger pushed",
        }
    }
}

/// A disturbance for the sim to start now; forces in the palm frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Disturb {
    /// A force on a fingertip (model order).
    PullFinger {
        /// The finger, model order.
        finger: usize,
        /// N, palm frame.
        force: Vector3<f64>,
        /// s.
        duration_s: f64,
    },
    /// A force at the object's centre of mass.
    PushObject {
        /// N, palm frame.
        force: Vector3<f64>,
        /// s.
        duration_s: f64,
    },
    /// The pendulum hung from the object.
    HangPendulum {
        /// Its mass over the object's.
        mass_fraction: f64,
    },
}

/// When a run's perturbation acts.
#[derive(Debug, Clone)]
pub struct PerturbationSchedule {
    perturbation: Perturbation,
    hung: bool,
    /// The rolling tasks already pushed.
    pushed: Vec<usize>,
}

impl PerturbationSchedule {
    /// The schedule of `perturbation`.
    pub fn new(perturbation: Perturbation) -> Self {
        Self {
            perturbation,
            hung: false,
            pushed: Vec::new(),
        }
    }

    /// The disturbances to start at observation `o` of the execution, given the executor's
    /// rolling segment now (`(task, start time)`, [`crate::gaiting::PlanExecutor::rolling_segment`]).
    pub fn step(&mut self, o: &Observation, rolling: Option<(usize, f64)>) -> Vec<Disturb> {
        let mut out = Vec::new();
        if self.perturbation == Perturbation::Pendulum && !self.hung {
            self.hung = true;
            out.push(Disturb::HangPendulum {
                mass_fraction: PENDULUM_MASS_FRACTION,
            });
        }
        let Some((task, t0)) = rolling else {
            return out;
        };
        if o.t - t0 < AFTER_S || self.pushed.contains(&task) {
            return out;
        }
        let away = |finger: usize| {
            (o.fingertips[finger] - o.object.translation.vector)
                .try_normalize(1e-9)
                .unwrap_or_else(Vector3::x)
        };
        match self.perturbation {
            Perturbation::Thumb => out.push(Disturb::PullFinger {
                finger: THUMB,
                force: away(THUMB) * FINGER_PULL_N,
                duration_s: FINGER_PULL_S,
            }),
            Perturbation::ObjectAndRing => {
                out.push(Disturb::PullFinger {
                    finger: RING,
                    force: away(RING) * FINGER_PULL_N,
                    duration_s: FINGER_PULL_S,
                });
                out.push(Disturb::PushObject {
                    force: Vector3::y() * OBJECT_PUSH_N,
                    duration_s: OBJECT_PUSH_S,
                });
            }
            Perturbation::None | Perturbation::Pendulum => return out,
        }
        self.pushed.push(task);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};

    fn at(t: f64) -> Observation {
        Observation {
            t,
            object: Isometry3::from_parts(
                Translation3::new(0.055, 0.0, 0.035),
                UnitQuaternion::identity(),
            ),
            fingertips: [
                Vector3::new(0.065, -0.03, 0.072),
                Vector3::new(0.045, 0.0, 0.072),
                Vector3::new(0.065, 0.03, 0.072),
                Vector3::new(0.065, -0.02, -0.002),
            ],
            in_contact: [true; 4],
        }
    }

    #[test]
    fn names_round_trip_and_unknown_ones_are_refused() {
        for p in Perturbation::ALL {
            assert_eq!(Perturbation::named(p.name()).unwrap(), p);
        }
        assert_eq!(Perturbation::None.file_stem(), "gaiting");
        assert_eq!(Perturbation::Thumb.file_stem(), "gaiting-thumb");
        assert!(Perturbation::named("earthquake").is_err());
    }

    #[test]
    fn the_thumb_is_pushed_away_once_per_rolling_task_after_its_start() {
        let mut s = PerturbationSchedule::new(Perturbation::Thumb);
        assert!(
            s.step(&at(1.0), None).is_empty(),
            "not while re-positioning"
        );
        assert!(s.step(&at(1.2), Some((0, 1.0))).is_empty(), "too early");
        let d = s.step(&at(1.5), Some((0, 1.0)));
        let [
            Disturb::PullFinger {
                finger,
                force,
                duration_s,
            },
        ] = d.as_slice()
        else {
            panic!("one pull, got {d:?}");
        };
        assert_eq!((*finger, *duration_s), (THUMB, FINGER_PULL_S));
        assert!((force.norm() - FINGER_PULL_N).abs() < 1e-12);
        let o = at(1.5);
        assert!(
            force.dot(&(o.fingertips[THUMB] - o.object.translation.vector)) > 0.0,
            "away from the object"
        );
        assert!(s.step(&at(1.6), Some((0, 1.0))).is_empty(), "once per task");
        assert_eq!(s.step(&at(9.0), Some((1, 8.0))).len(), 1, "task II again");
    }

    #[test]
    fn the_pendulum_hangs_at_the_start_and_the_ring_comes_with_the_object() {
        let mut s = PerturbationSchedule::new(Perturbation::Pendulum);
        assert_eq!(
            s.step(&at(0.0), None),
            vec![Disturb::HangPendulum { mass_fraction: 0.2 }]
        );
        assert!(s.step(&at(5.0), Some((0, 1.0))).is_empty());
        let mut s = PerturbationSchedule::new(Perturbation::ObjectAndRing);
        let d = s.step(&at(2.0), Some((0, 1.0)));
        assert!(matches!(
            d.as_slice(),
            [
                Disturb::PullFinger { finger: RING, .. },
                Disturb::PushObject { .. }
            ]
        ));
        assert!(
            PerturbationSchedule::new(Perturbation::None)
                .step(&at(2.0), Some((0, 1.0)))
                .is_empty()
        );
    }
}
