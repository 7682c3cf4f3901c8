//! Disturbances (issue 3 item 6; Fig 6 and Fig 18), as the plain API the bus layer calls.
//! Mirrors handsync.v1.Disturbance.

use handsync_hand::Finger;
use nalgebra::Vector3;

/// Largest disturbance force, N (|f|): the paper's pushes and pulls are a few newtons; far
/// beyond the hand's own forces a request is a mistake or an attack (a 1e30 N push made
/// MuJoCo diverge and the sim exit).
pub const MAX_DISTURBANCE_FORCE_N: f64 = 100.0;
/// Longest timed disturbance, s.
pub const MAX_DISTURBANCE_DURATION_S: f64 = 600.0;
/// Largest internal-mass displacement, m (it is clamped to the mass's travel anyway).
pub const MAX_MASS_SHIFT_M: f64 = 0.1;

/// One disturbance request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Disturbance {
    /// Hold one finger's joints where they are for `duration_s` (an obstacle, Fig 6): joint
    /// equality constraints, so the motors cannot move it.
    BlockFinger {
        /// The finger.
        finger: Finger,
        /// How long (s).
        duration_s: f64,
    },
    /// Apply `force` (N, world frame) at the object's centre of mass for `duration_s`.
    PushObject {
        /// The force (N, world frame).
        force: Vector3<f64>,
        /// How long (s).
        duration_s: f64,
    },
    /// Apply `force` (N, world frame) at a fingertip's centre of mass for `duration_s`.
    PullFinger {
        /// The finger.
        finger: Finger,
        /// The force (N, world frame).
        force: Vector3<f64>,
        /// How long (s).
        duration_s: f64,
    },
    /// Hang a pendulum of `mass_fraction` × the object's mass on a 0.1 m wire from the
    /// object's centre (Fig 18: 20 %).
    HangPendulum {
        /// The pendulum's mass over the object's.
        mass_fraction: f64,
    },
    /// Move the object's internal mass (tumbler rice, glass water) by `displacement` (m, object
    /// frame), within its travel.
    ShiftMass {
        /// The displacement (m, object frame).
        displacement: Vector3<f64>,
    },
}

impl Disturbance {
    /// Check the request's numbers: finite; durations in (0, [`MAX_DISTURBANCE_DURATION_S`]];
    /// forces up to [`MAX_DISTURBANCE_FORCE_N`]; mass fraction in (0, 1]; displacement up to
    /// [`MAX_MASS_SHIFT_M`].
    pub fn validate(&self) -> Result<(), String> {
        let duration_ok = |d: f64| d.is_finite() && d > 0.0 && d <= MAX_DISTURBANCE_DURATION_S;
        let vec_ok = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        match self {
            Disturbance::BlockFinger { duration_s, .. } if !duration_ok(*duration_s) => {
                Err(format!(
                    "duration {duration_s} s must be finite, > 0 and at most {MAX_DISTURBANCE_DURATION_S}"
                ))
            }
            Disturbance::PushObject { force, duration_s }
            | Disturbance::PullFinger {
                force, duration_s, ..
            } if !(duration_ok(*duration_s) && vec_ok(force)) => Err(format!(
                "force {force:?} / duration {duration_s} s must be finite, duration in (0, {MAX_DISTURBANCE_DURATION_S}]"
            )),
            Disturbance::PushObject { force, .. } | Disturbance::PullFinger { force, .. }
                if force.norm() > MAX_DISTURBANCE_FORCE_N =>
            {
                Err(format!(
                    "force of {:.3e} N exceeds the {MAX_DISTURBANCE_FORCE_N} N limit",
                    force.norm()
                ))
            }
            Disturbance::HangPendulum { mass_fraction }
                if !(mass_fraction.is_finite()
                    && *mass_fraction > 0.0
                    && *mass_fraction <= 1.0) =>
            {
                Err(format!("mass fraction {mass_fraction} outside (0, 1]"))
            }
            Disturbance::ShiftMass { displacement }
                if !(vec_ok(displacement) && displacement.norm() <= MAX_MASS_SHIFT_M) =>
            {
                Err(format!(
                    "displacement {displacement:?} must be finite, at most {MAX_MASS_SHIFT_M} m"
                ))
            }
            _ => Ok(()),
        }
    }
}

/// The timed disturbances in force (fixed storage, no allocation while stepping).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct ActiveDisturbances {
    /// Until when each finger is blocked.
    pub block_until: [Option<f64>; 4],
    pub push: Option<(f64, Vector3<f64>)>,
    pub pull: [Option<(f64, Vector3<f64>)>; 4],
    pub pendulum_hung: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_rejects_bad_numbers() {
        assert!(
            Disturbance::BlockFinger {
                finger: Finger::Index,
                duration_s: 0.0
            }
            .validate()
            .is_err()
        );
        assert!(
            Disturbance::BlockFinger {
                finger: Finger::Index,
                duration_s: 1.0
            }
            .validate()
            .is_ok()
        );
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        assert!(
            Disturbance::PushObject {
                force: nan,
                duration_s: 1.0
            }
            .validate()
            .is_err()
        );
        assert!(
            Disturbance::PullFinger {
                finger: Finger::Thumb,
                force: Vector3::x(),
                duration_s: f64::INFINITY
            }
            .validate()
            .is_err()
        );
        assert!(
            Disturbance::HangPendulum { mass_fraction: 0.0 }
                .validate()
                .is_err()
        );
        assert!(
            Disturbance::HangPendulum { mass_fraction: 0.2 }
                .validate()
                .is_ok()
        );
        assert!(
            Disturbance::ShiftMass { displacement: nan }
                .validate()
                .is_err()
        );
        let push = |f: f64| Disturbance::PushObject {
            force: Vector3::new(0.0, 0.0, f),
            duration_s: 0.5,
        };
        assert!(push(MAX_DISTURBANCE_FORCE_N).validate().is_ok());
        let e = push(1e30).validate().unwrap_err();
        assert!(e.contains("exceeds the 100 N limit"), "{e}");
        assert!(
            Disturbance::PullFinger {
                finger: Finger::Index,
                force: Vector3::new(0.0, 1e30, 0.0),
                duration_s: 0.1,
            }
            .validate()
            .is_err()
        );
        assert!(
            Disturbance::BlockFinger {
                finger: Finger::Index,
                duration_s: 1e9
            }
            .validate()
            .is_err()
        );
        assert!(
            Disturbance::ShiftMass {
                displacement: Vector3::new(1e30, 0.0, 0.0)
            }
            .validate()
            .is_err()
        );
    }
}
