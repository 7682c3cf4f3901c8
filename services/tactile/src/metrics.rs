//! Table IV's metric: the absolute angle between estimated and true normal, in degrees.

use serde::{Deserialize, Serialize};

/// Angle between two 3-vectors in degrees (0 when either is zero). Uses atan2(‖a×b‖, a·b),
/// accurate for small angles where acos is not.
pub fn angle_deg(a: [f32; 3], b: [f32; 3]) -> f64 {
    let a = nalgebra::Vector3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    let b = nalgebra::Vector3::new(b[0] as f64, b[1] as f64, b[2] as f64);
    a.cross(&b).norm().atan2(a.dot(&b)).to_degrees()
}

/// Mean ± standard deviation (population) of a set of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Mean.
    pub mean: f64,
    /// Population standard deviation.
    pub std: f64,
}

impl MeanStd {
    /// Of `values` (NaN for none).
    pub fn of(values: &[f64]) -> MeanStd {
        if values.is_empty() {
            return MeanStd {
                mean: f64::NAN,
                std: f64::NAN,
            };
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        MeanStd {
            mean,
            std: var.sqrt(),
        }
    }
}

impl std::fmt::Display for MeanStd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:.2}° ± {:.2}°", self.mean, self.std)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles() {
        assert!(angle_deg([1.0, 0.0, 0.0], [1.0, 0.0, 0.0]).abs() < 1e-9);
        assert!((angle_deg([1.0, 0.0, 0.0], [0.0, 2.0, 0.0]) - 90.0).abs() < 1e-9);
        assert!((angle_deg([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]) - 180.0).abs() < 1e-9);
        let m = MeanStd::of(&[1.0, 3.0]);
        assert_eq!((m.mean, m.std), (2.0, 1.0));
    }
}
