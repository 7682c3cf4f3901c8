//! Appendix C, ground truth from motion capture: the contact normal in the fingertip frame from
//! the fingertip quaternion q_f and the contact-plane quaternion q_c (both in the OptiTrack
//! frame {O}).

use nalgebra::{Quaternion, Vector3};

use crate::TactileError;

/// Appendix C: q' = q_f ⊗ q̄_c = [w, x, y, z] and
/// n̂ᴮ = [ −2(xz + wy), −2(yz − wx), 1 − 2(w² + z²) ].
///
/// For a unit q' this is −R(q')·ẑ: minus the contact plane's z axis seen through q' (the paper's
/// third component 1 − 2(w² + z²) equals −(1 − 2(x² + y²)) when ‖q'‖ = 1). Quaternions are given
/// as `[w, x, y, z]` and are normalised first; a zero or non-finite quaternion is an error.
pub fn normal_from_quaternions(
    q_finger: [f64; 4],
    q_contact: [f64; 4],
) -> Result<Vector3<f64>, TactileError> {
    let unit = |q: [f64; 4], name: &str| {
        let q = Quaternion::new(q[0], q[1], q[2], q[3]);
        let n = q.norm();
        if !n.is_finite() || n < 1e-9 {
            return Err(TactileError::Invalid(format!(
                "{name} quaternion is zero or not finite"
            )));
        }
        Ok(q / n)
    };
    let qf = unit(q_finger, "fingertip")?;
    let qc = unit(q_contact, "contact-plane")?;
    let qp = qf * qc.conjugate();
    let (w, x, y, z) = (qp.w, qp.i, qp.j, qp.k);
    Ok(Vector3::new(
        -2.0 * (x * z + w * y),
        -2.0 * (y * z - w * x),
        1.0 - 2.0 * (w * w + z * z),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    #[test]
    fn identity_gives_minus_z() {
        let n = normal_from_quaternions([1.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]).unwrap();
        assert!((n - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
    }

    #[test]
    fn equals_minus_rotated_z_axis() {
        let qf = UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1);
        let qc = UnitQuaternion::from_euler_angles(-0.2, 0.4, 0.25);
        let c = |q: &UnitQuaternion<f64>| [q.w, q.i, q.j, q.k];
        let n = normal_from_quaternions(c(&qf), c(&qc)).unwrap();
        let expected = -((qf * qc.inverse()) * Vector3::z());
        assert!((n - expected).norm() < 1e-12, "{n} vs {expected}");
        assert!((n.norm() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn scaled_quaternions_are_normalised_and_zero_rejected() {
        let a = normal_from_quaternions([2.0, 0.0, 0.0, 0.0], [0.0, 0.0, 3.0, 0.0]).unwrap();
        assert!((a.norm() - 1.0).abs() < 1e-12);
        assert!(normal_from_quaternions([0.0; 4], [1.0, 0.0, 0.0, 0.0]).is_err());
        assert!(normal_from_quaternions([1.0, f64::NAN, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]).is_err());
    }
}
