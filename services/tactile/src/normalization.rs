//! Input normalisation x̃ = (ρ − μ) / σ per electrode, fitted on the training set and saved with
//! the model (the network never sees raw counts).

use serde::{Deserialize, Serialize};

use crate::dataset::Sample;
use crate::{ELECTRODE_COUNT, TactileError};

/// Per-electrode mean and standard deviation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputNormalization {
    /// Per-electrode mean.
    pub mean: Vec<f32>,
    /// Per-electrode standard deviation.
    pub std: Vec<f32>,
}

impl InputNormalization {
    /// Fitted on `samples` (σ floored at 1e-6 so a constant electrode does not divide by zero).
    pub fn fit(samples: &[Sample]) -> Result<InputNormalization, TactileError> {
        if samples.is_empty() {
            return Err(TactileError::TooSmall(
                "no samples to fit the normalisation".into(),
            ));
        }
        let n = samples.len() as f64;
        let mut mean = [0f64; ELECTRODE_COUNT];
        for s in samples {
            for (m, e) in mean.iter_mut().zip(&s.electrodes) {
                *m += *e as f64 / n;
            }
        }
        let mut var = [0f64; ELECTRODE_COUNT];
        for s in samples {
            for i in 0..ELECTRODE_COUNT {
                let d = s.electrodes[i] as f64 - mean[i];
                var[i] += d * d / n;
            }
        }
        Ok(InputNormalization {
            mean: mean.iter().map(|m| *m as f32).collect(),
            std: var.iter().map(|v| (v.sqrt() as f32).max(1e-6)).collect(),
        })
    }

    /// The identity (μ = 0, σ = 1).
    pub fn identity() -> InputNormalization {
        InputNormalization {
            mean: vec![0.0; ELECTRODE_COUNT],
            std: vec![1.0; ELECTRODE_COUNT],
        }
    }

    /// Checks sizes and values (after reading from a file).
    pub fn validate(&self) -> Result<(), TactileError> {
        if self.mean.len() != ELECTRODE_COUNT || self.std.len() != ELECTRODE_COUNT {
            return Err(TactileError::Invalid(format!(
                "normalisation has {} means and {} deviations, expected {ELECTRODE_COUNT}",
                self.mean.len(),
                self.std.len()
            )));
        }
        if self.mean.iter().any(|m| !m.is_finite())
            || self.std.iter().any(|s| !s.is_finite() || *s <= 0.0)
        {
            return Err(TactileError::Invalid(
                "normalisation has a non-finite mean or a non-positive deviation".into(),
            ));
        }
        Ok(())
    }
}
