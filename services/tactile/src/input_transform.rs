//! Per-sample transforms of the electrode vector ρ ∈ ℝ¹⁹ applied before the per-feature
//! standardisation (issue 19): a firmer or lighter press of the same contact scales ρ roughly
//! as a whole, so dividing it by its own length leaves the pattern that carries the normal's
//! direction and removes the press's strength, which varies between sessions. The length can be
//! kept as one extra input (its logarithm, so that a scale becomes a shift).
//!
//! The same function is used in training (as tensor operations, [`InputTransform::apply_tensor`])
//! and at inference (on the CPU before the network, [`InputTransform::apply`], which also rejects
//! a vector it cannot transform); a test checks that the two agree.

use serde::{Deserialize, Serialize};
use tch::{Kind, Tensor};

use crate::{ELECTRODE_COUNT, TactileError};

/// Smallest norm (raw units) a vector may have to be divided by it: below it the direction is
/// undefined (an all-zero reading); training clamps to it so augmentation cannot make NaNs.
pub const MIN_NORM: f32 = 1e-6;

/// What the network sees of a reading ρ, before the per-feature standardisation (μ, σ).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InputTransform {
    /// ρ as it is (the paper's; every model trained before issue 19's part 2).
    #[default]
    Raw,
    /// ρ / ‖ρ‖₂: invariant to scaling the whole vector.
    L2,
    /// ρ / ‖ρ‖₂ and ln ‖ρ‖₂ (20 inputs): the direction, and the strength as a separate input.
    L2LogNorm,
    /// ρ / ‖ρ‖₁.
    L1,
    /// ρ / ‖ρ‖₁ and ln ‖ρ‖₁ (20 inputs).
    L1LogNorm,
    /// ρ − ρ̄, ρ̄ the mean over the 19 electrodes: removes a common-mode offset.
    MeanResidual,
    /// (ρ − ρ̄) / ‖ρ − ρ̄‖₂: a common-mode offset and the scale removed.
    MeanResidualL2,
}

impl InputTransform {
    /// Every transform, in the order of the command line's help.
    pub const ALL: [InputTransform; 7] = [
        InputTransform::Raw,
        InputTransform::L2,
        InputTransform::L2LogNorm,
        InputTransform::L1,
        InputTransform::L1LogNorm,
        InputTransform::MeanResidual,
        InputTransform::MeanResidualL2,
    ];

    /// The name used on the command line and in the JSON.
    pub fn name(self) -> &'static str {
        match self {
            InputTransform::Raw => "raw",
            InputTransform::L2 => "l2",
            InputTransform::L2LogNorm => "l2-log-norm",
            InputTransform::L1 => "l1",
            InputTransform::L1LogNorm => "l1-log-norm",
            InputTransform::MeanResidual => "mean-residual",
            InputTransform::MeanResidualL2 => "mean-residual-l2",
        }
    }

    /// Inputs of the network: 19, or 20 with the log-norm.
    pub fn features(self) -> usize {
        match self {
            InputTransform::L2LogNorm | InputTransform::L1LogNorm => ELECTRODE_COUNT + 1,
            _ => ELECTRODE_COUNT,
        }
    }

    fn centred(self) -> bool {
        matches!(
            self,
            InputTransform::MeanResidual | InputTransform::MeanResidualL2
        )
    }

    /// The norm that divides ρ (1 or 2), if any.
    fn norm_order(self) -> Option<u8> {
        match self {
            InputTransform::L2 | InputTransform::L2LogNorm | InputTransform::MeanResidualL2 => {
                Some(2)
            }
            InputTransform::L1 | InputTransform::L1LogNorm => Some(1),
            InputTransform::Raw | InputTransform::MeanResidual => None,
        }
    }

    /// Writes the features of one reading into `out` (length [`features`](Self::features)).
    /// Errors, without touching the network, on a non-finite value or, for the transforms that
    /// divide by the norm, a norm below [`MIN_NORM`] (an all-zero reading has no direction).
    pub fn apply(self, rho: &[f32; ELECTRODE_COUNT], out: &mut [f32]) -> Result<(), TactileError> {
        if out.len() != self.features() {
            return Err(TactileError::Invalid(format!(
                "{} features wanted, room for {}",
                self.features(),
                out.len()
            )));
        }
        if let Some(i) = rho.iter().position(|v| !v.is_finite()) {
            return Err(TactileError::Invalid(format!(
                "electrode {i} is not finite ({})",
                rho[i]
            )));
        }
        let offset = if self.centred() {
            // in f64: the mean of 19 values of a few thousand is exact enough either way, but the
            // tensor path sums in f32 and this keeps the two within rounding of each other
            rho.iter().map(|v| f64::from(*v)).sum::<f64>() as f32 / ELECTRODE_COUNT as f32
        } else {
            0.0
        };
        for (o, v) in out.iter_mut().zip(rho) {
            *o = v - offset;
        }
        let Some(order) = self.norm_order() else {
            return Ok(());
        };
        let x = &mut out[..ELECTRODE_COUNT];
        let norm = match order {
            1 => x.iter().map(|v| f64::from(v.abs())).sum::<f64>(),
            _ => x.iter().map(|v| f64::from(*v).powi(2)).sum::<f64>().sqrt(),
        } as f32;
        if norm < MIN_NORM {
            return Err(TactileError::Invalid(format!(
                "input transform {}: the reading's L{order} norm is {norm} (all zero?), \
                 below {MIN_NORM}: it has no direction",
                self.name()
            )));
        }
        if !norm.is_finite() {
            // finite values whose norm overflows f32 (far outside any ADC's range)
            return Err(TactileError::Invalid(format!(
                "input transform {}: the reading's L{order} norm overflows",
                self.name()
            )));
        }
        for v in x.iter_mut() {
            *v /= norm;
        }
        if self.features() > ELECTRODE_COUNT {
            out[ELECTRODE_COUNT] = norm.ln();
        }
        Ok(())
    }

    /// The features of a batch: [`apply`](Self::apply) row by row into one flat (n × features)
    /// buffer; the error names the row.
    pub fn apply_rows(self, rows: &[[f32; ELECTRODE_COUNT]]) -> Result<Vec<f32>, TactileError> {
        let f = self.features();
        let mut out = vec![0f32; rows.len() * f];
        for (k, (rho, o)) in rows.iter().zip(out.chunks_exact_mut(f)).enumerate() {
            self.apply(rho, o)
                .map_err(|e| TactileError::Invalid(format!("input row {k}: {e}")))?;
        }
        Ok(out)
    }

    /// The same on an (n × 19) tensor, differentiably (training: after the augmentation); the
    /// norm is clamped at [`MIN_NORM`] instead of rejected.
    pub fn apply_tensor(self, xs: &Tensor) -> Tensor {
        let dim = [-1i64];
        let mut x = if self.centred() {
            xs - xs.mean_dim(dim.as_slice(), true, Kind::Float)
        } else {
            xs.shallow_clone()
        };
        let Some(order) = self.norm_order() else {
            return x;
        };
        let norm = match order {
            1 => x.abs().sum_dim_intlist(dim.as_slice(), true, Kind::Float),
            _ => (&x * &x)
                .sum_dim_intlist(dim.as_slice(), true, Kind::Float)
                .sqrt(),
        }
        .clamp_min(f64::from(MIN_NORM));
        x = &x / &norm;
        if self.features() > ELECTRODE_COUNT {
            x = Tensor::cat(&[x, norm.log()], 1);
        }
        x
    }
}

impl std::fmt::Display for InputTransform {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for InputTransform {
    type Err = TactileError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        InputTransform::ALL
            .into_iter()
            .find(|t| t.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = InputTransform::ALL.iter().map(|t| t.name()).collect();
                TactileError::Invalid(format!(
                    "unknown input transform {s:?}, expected one of {}",
                    names.join(", ")
                ))
            })
    }
}

#[cfg(test)]
mod tests;
