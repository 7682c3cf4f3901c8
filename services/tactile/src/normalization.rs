//! Input normalisation x̃ = (t(ρ) − μ) / σ per feature, fitted on the training set and saved with
//! the model (the network never sees raw counts); t is the per-sample [`InputTransform`]
//! (the identity for every model trained before it existed, whose JSON has no `transform`).

use serde::{Deserialize, Serialize};

use crate::TactileError;
use crate::dataset::Sample;
use crate::input_transform::InputTransform;

/// The per-sample transform, then per-feature mean and standard deviation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputNormalization {
    /// Per-sample transform of the electrodes (absent in older files: [`InputTransform::Raw`]).
    #[serde(default, skip_serializing_if = "is_raw")]
    pub transform: InputTransform,
    /// Per-feature mean (one per [`InputTransform::features`]).
    pub mean: Vec<f32>,
    /// Per-feature standard deviation.
    pub std: Vec<f32>,
}

fn is_raw(t: &InputTransform) -> bool {
    *t == InputTransform::Raw
}

impl InputNormalization {
    /// Fitted on the raw electrodes of `samples` (σ floored at 1e-6 so a constant electrode
    /// does not divide by zero).
    pub fn fit(samples: &[Sample]) -> Result<InputNormalization, TactileError> {
        InputNormalization::fit_transformed(samples, InputTransform::Raw)
    }

    /// Fitted on `transform` of `samples` (errors on a sample the transform rejects).
    pub fn fit_transformed(
        samples: &[Sample],
        transform: InputTransform,
    ) -> Result<InputNormalization, TactileError> {
        if samples.is_empty() {
            return Err(TactileError::TooSmall(
                "no samples to fit the normalisation".into(),
            ));
        }
        let f = transform.features();
        let n = samples.len() as f64;
        let mut features = vec![0f32; samples.len() * f];
        for (k, (s, o)) in samples.iter().zip(features.chunks_exact_mut(f)).enumerate() {
            transform
                .apply(&s.electrodes, o)
                .map_err(|e| TactileError::Invalid(format!("training sample {k}: {e}")))?;
        }
        let mut mean = vec![0f64; f];
        for row in features.chunks_exact(f) {
            for (m, e) in mean.iter_mut().zip(row) {
                *m += *e as f64 / n;
            }
        }
        let mut var = vec![0f64; f];
        for row in features.chunks_exact(f) {
            for i in 0..f {
                let d = row[i] as f64 - mean[i];
                var[i] += d * d / n;
            }
        }
        Ok(InputNormalization {
            transform,
            mean: mean.iter().map(|m| *m as f32).collect(),
            std: var.iter().map(|v| (v.sqrt() as f32).max(1e-6)).collect(),
        })
    }

    /// The same μ with one σ for every feature, the root mean of the variances (the features
    /// keep their relative sizes: [`crate::Standardise::Global`]).
    pub fn with_common_std(mut self) -> InputNormalization {
        let n = self.std.len().max(1) as f64;
        let common = (self.std.iter().map(|s| f64::from(*s).powi(2)).sum::<f64>() / n).sqrt();
        let common = (common as f32).max(1e-6);
        self.std.iter_mut().for_each(|s| *s = common);
        self
    }

    /// The identity (raw inputs, μ = 0, σ = 1).
    pub fn identity() -> InputNormalization {
        let f = InputTransform::Raw.features();
        InputNormalization {
            transform: InputTransform::Raw,
            mean: vec![0.0; f],
            std: vec![1.0; f],
        }
    }

    /// Checks sizes and values (after reading from a file).
    pub fn validate(&self) -> Result<(), TactileError> {
        let f = self.transform.features();
        if self.mean.len() != f || self.std.len() != f {
            return Err(TactileError::Invalid(format!(
                "normalisation has {} means and {} deviations, expected {f} (input transform {})",
                self.mean.len(),
                self.std.len(),
                self.transform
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
