//! The tracking error of an in-hand motion (Table II, Fig 15): how much of the commanded
//! motion the object has not made, in % of the commanded motion.
//!
//! Translation: achieved = (p − p_ref) · â; rotation: the rotation vector of q q_ref⁻¹
//! (palm axes) projected on the commanded axis â. Error = 100 (commanded − achieved) /
//! commanded: positive short of the target, negative past it. The steady-state error is the
//! mean over the last `steady_window_s` of the manipulation.

use nalgebra::{UnitQuaternion, Vector3};

use crate::protocol::Motion;
use crate::trial::{PoseSample, unit_quaternion};

/// The target pose (position, orientation w x y z) that `motion` commands from the reference.
pub fn target_pose(
    motion: Motion,
    position: [f64; 3],
    orientation: [f64; 4],
) -> ([f64; 3], [f64; 4]) {
    match motion {
        Motion::Translation { axis, distance } => (
            [
                position[0] + axis[0] * distance,
                position[1] + axis[1] * distance,
                position[2] + axis[2] * distance,
            ],
            orientation,
        ),
        Motion::Rotation { axis, angle } => {
            let turn = UnitQuaternion::from_scaled_axis(Vector3::from(axis) * angle);
            let q = turn * unit_quaternion(orientation);
            (position, [q.w, q.i, q.j, q.k])
        }
    }
}

/// Tracking error (% of the commanded motion) of `sample` against the reference.
pub fn error_pct(motion: Motion, reference: &PoseSample, sample: &PoseSample) -> f64 {
    match motion {
        Motion::Translation { axis, distance } => {
            let d: f64 = (0..3)
                .map(|i| (sample.position[i] - reference.position[i]) * axis[i])
                .sum();
            100.0 * (distance - d) / distance
        }
        Motion::Rotation { axis, angle } => {
            let rel = sample.rotation() * reference.rotation().inverse();
            let achieved = rel.scaled_axis().dot(&Vector3::from(axis));
            100.0 * (angle - achieved) / angle
        }
    }
}

/// Mean error over the samples with `t ≥ from` (NaN when there are none).
pub fn steady_state_error_pct(
    motion: Motion,
    reference: &PoseSample,
    samples: &[PoseSample],
    from: f64,
) -> f64 {
    let errs: Vec<f64> = samples
        .iter()
        .filter(|s| s.t >= from)
        .map(|s| error_pct(motion, reference, s))
        .collect();
    if errs.is_empty() {
        f64::NAN
    } else {
        errs.iter().sum::<f64>() / errs.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::InHandTask;

    fn pose(t: f64, p: [f64; 3], q: [f64; 4]) -> PoseSample {
        PoseSample {
            t,
            position: p,
            orientation: q,
            contacts: 4,
            thumb: true,
        }
    }

    #[test]
    fn reaching_the_target_is_zero_error_half_way_fifty() {
        let q0 = {
            let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.1);
            [q.w, q.i, q.j, q.k]
        };
        let r = pose(0.0, [0.05, 0.0, 0.03], q0);
        for task in InHandTask::ALL {
            let m = task.motion(&crate::Protocol::full());
            let (p, q) = target_pose(m, r.position, r.orientation);
            assert!(error_pct(m, &r, &pose(1.0, p, q)).abs() < 1e-9, "{task:?}");
            assert!((error_pct(m, &r, &r) - 100.0).abs() < 1e-9);
            let half = match m {
                Motion::Translation { axis, distance } => target_pose(
                    Motion::Translation {
                        axis,
                        distance: distance / 2.0,
                    },
                    r.position,
                    q0,
                ),
                Motion::Rotation { axis, angle } => target_pose(
                    Motion::Rotation {
                        axis,
                        angle: angle / 2.0,
                    },
                    r.position,
                    q0,
                ),
            };
            let e = error_pct(m, &r, &pose(1.0, half.0, half.1));
            assert!((e - 50.0).abs() < 1e-9, "{task:?}: {e}");
        }
    }

    #[test]
    fn steady_state_is_the_window_mean() {
        let m = InHandTask::Translate20mm.motion(&crate::Protocol::full());
        let r = pose(0.0, [0.0; 3], [1.0, 0.0, 0.0, 0.0]);
        let s: Vec<PoseSample> = [0.0, 0.010, 0.018, 0.022]
            .iter()
            .enumerate()
            .map(|(k, y)| pose(k as f64, [0.0, *y, 0.0], [1.0, 0.0, 0.0, 0.0]))
            .collect();
        let e = steady_state_error_pct(m, &r, &s, 2.0);
        assert!((e - 0.0).abs() < 1e-9, "(10 − 10)/2 = 0, got {e}");
        assert!(steady_state_error_pct(m, &r, &s, 9.0).is_nan());
    }
}
