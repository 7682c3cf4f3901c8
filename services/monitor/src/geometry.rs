//! Small geometry for the object pose error against the task goal.

use handsync_proto::v1::{Quat, Vec3};

/// `[x, y, z]` of a vector (zero when absent).
pub fn arr(v: &Option<Vec3>) -> [f64; 3] {
    v.as_ref().map_or([0.0; 3], |v| [v.x, v.y, v.z])
}

/// Euclidean distance between two points.
pub fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The rotation angle (rad, in [0, π]) taking `a` to `b`: 2·acos(|⟨a, b⟩|) of the normalised
/// quaternions; `None` when either is absent or zero.
pub fn rotation_angle(a: &Option<Quat>, b: &Option<Quat>) -> Option<f64> {
    let (a, b) = (a.as_ref()?, b.as_ref()?);
    let na = (a.w * a.w + a.x * a.x + a.y * a.y + a.z * a.z).sqrt();
    let nb = (b.w * b.w + b.x * b.x + b.y * b.y + b.z * b.z).sqrt();
    if na < 1e-12 || nb < 1e-12 || !na.is_finite() || !nb.is_finite() {
        return None;
    }
    let dot = ((a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z) / (na * nb)).abs();
    Some(2.0 * dot.min(1.0).acos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_of_a_quarter_turn() {
        let id = Some(Quat {
            w: 1.0,
            ..Default::default()
        });
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let z90 = Some(Quat {
            w: s,
            z: s,
            ..Default::default()
        });
        let a = rotation_angle(&id, &z90).unwrap();
        assert!((a - std::f64::consts::FRAC_PI_2).abs() < 1e-9, "{a}");
        // q and −q are the same rotation.
        let neg = Some(Quat {
            w: -s,
            z: -s,
            ..Default::default()
        });
        assert!(rotation_angle(&z90, &neg).unwrap() < 1e-6);
        assert_eq!(rotation_angle(&id, &Some(Quat::default())), None);
        assert_eq!(rotation_angle(&id, &None), None);
    }

    #[test]
    fn distance_is_euclidean() {
        assert!((distance([0.0; 3], [3.0, 4.0, 0.0]) - 5.0).abs() < 1e-12);
        assert_eq!(arr(&None), [0.0; 3]);
    }
}
