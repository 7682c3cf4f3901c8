//! Observation sequences handed to the sampler: several sequences sharing one model.

use crate::error::{Result, SegmenterError};

/// Several observation sequences of one dimension `dim`, each stored row-major (`T × dim`,
/// one observation contiguous). Validated on construction — also when deserialised (e.g. from
/// the bus): non-empty, equal dimension, finite.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "RawObservations")]
pub struct Observations {
    dim: usize,
    sequences: Vec<Vec<f64>>,
}

/// The unvalidated wire form of [`Observations`].
#[derive(serde::Deserialize)]
struct RawObservations {
    dim: usize,
    sequences: Vec<Vec<f64>>,
}

impl TryFrom<RawObservations> for Observations {
    type Error = SegmenterError;
    fn try_from(raw: RawObservations) -> Result<Self> {
        Self::new(raw.dim, raw.sequences)
    }
}

impl Observations {
    /// Builds the set, rejecting empty sets, empty sequences, lengths that are not a multiple of
    /// `dim`, and NaN or infinite values (the error names the sequence, step and dimension).
    pub fn new(dim: usize, sequences: Vec<Vec<f64>>) -> Result<Self> {
        if dim == 0 {
            return Err(SegmenterError::InvalidObservations(
                "dimension must be at least 1".into(),
            ));
        }
        if sequences.is_empty() {
            return Err(SegmenterError::InvalidObservations(
                "no sequences given".into(),
            ));
        }
        for (s, seq) in sequences.iter().enumerate() {
            if seq.is_empty() || seq.len() % dim != 0 {
                return Err(SegmenterError::InvalidObservations(format!(
                    "sequence {s} has {} values, not a positive multiple of dimension {dim}",
                    seq.len()
                )));
            }
            if let Some(i) = seq.iter().position(|v| !v.is_finite()) {
                return Err(SegmenterError::InvalidObservations(format!(
                    "sequence {s}, step {}, dimension {}: value {} is not finite",
                    i / dim,
                    i % dim,
                    seq[i]
                )));
            }
        }
        Ok(Self { dim, sequences })
    }

    /// Builds the set from sequences of observation rows.
    pub fn from_rows(sequences: &[Vec<Vec<f64>>]) -> Result<Self> {
        let dim = sequences
            .first()
            .and_then(|s| s.first())
            .map(|r| r.len())
            .unwrap_or(0);
        let mut flat = Vec::with_capacity(sequences.len());
        for (s, seq) in sequences.iter().enumerate() {
            let mut v = Vec::with_capacity(seq.len() * dim);
            for (t, row) in seq.iter().enumerate() {
                if row.len() != dim {
                    return Err(SegmenterError::InvalidObservations(format!(
                        "sequence {s}, step {t}: {} values, expected {dim}",
                        row.len()
                    )));
                }
                v.extend_from_slice(row);
            }
            flat.push(v);
        }
        Self::new(dim, flat)
    }

    /// Observation dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of sequences.
    pub fn num_sequences(&self) -> usize {
        self.sequences.len()
    }

    /// Length (steps) of sequence `s`.
    pub fn len_of(&self, s: usize) -> usize {
        self.sequences[s].len() / self.dim
    }

    /// Total number of steps over all sequences.
    pub fn total_len(&self) -> usize {
        self.sequences.iter().map(|s| s.len() / self.dim).sum()
    }

    /// Sequence `s`, row-major.
    pub fn sequence(&self, s: usize) -> &[f64] {
        &self.sequences[s]
    }

    /// All sequences.
    pub fn sequences(&self) -> &[Vec<f64>] {
        &self.sequences
    }

    /// Per-dimension mean and (population) variance over all steps.
    pub fn mean_and_variance(&self) -> (Vec<f64>, Vec<f64>) {
        let d = self.dim;
        let n = self.total_len() as f64;
        let mut mean = vec![0.0; d];
        for seq in &self.sequences {
            for row in seq.chunks_exact(d) {
                for (m, v) in mean.iter_mut().zip(row) {
                    *m += v;
                }
            }
        }
        mean.iter_mut().for_each(|m| *m /= n);
        let mut var = vec![0.0; d];
        for seq in &self.sequences {
            for row in seq.chunks_exact(d) {
                for i in 0..d {
                    let e = row[i] - mean[i];
                    var[i] += e * e;
                }
            }
        }
        var.iter_mut().for_each(|v| *v /= n);
        (mean, var)
    }

    /// A copy with every dimension shifted and scaled to zero mean and unit variance
    /// (dimensions of zero variance are only shifted).
    pub fn standardized(&self) -> Self {
        let (mean, var) = self.mean_and_variance();
        let inv: Vec<f64> = var
            .iter()
            .map(|v| if *v > 0.0 { 1.0 / v.sqrt() } else { 1.0 })
            .collect();
        let d = self.dim;
        let sequences = self
            .sequences
            .iter()
            .map(|seq| {
                seq.iter()
                    .enumerate()
                    .map(|(i, v)| (v - mean[i % d]) * inv[i % d])
                    .collect()
            })
            .collect();
        Self { dim: d, sequences }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_shapes_and_values() {
        assert!(Observations::new(0, vec![vec![1.0]]).is_err());
        assert!(Observations::new(2, vec![]).is_err());
        assert!(Observations::new(2, vec![vec![1.0, 2.0, 3.0]]).is_err());
        let e = Observations::new(2, vec![vec![1.0, 2.0, f64::NAN, 0.0]]).unwrap_err();
        assert!(e.to_string().contains("step 1, dimension 0"), "{e}");
        assert!(Observations::from_rows(&[vec![vec![1.0, 2.0], vec![1.0]]]).is_err());
    }

    #[test]
    fn deserialisation_validates() {
        let ok: Observations =
            serde_json::from_str(r#"{"dim":2,"sequences":[[1.0,2.0]]}"#).unwrap();
        assert_eq!(ok.total_len(), 1);
        assert!(serde_json::from_str::<Observations>(r#"{"dim":2,"sequences":[[1.0]]}"#).is_err());
        assert!(serde_json::from_str::<Observations>(r#"{"dim":0,"sequences":[[1.0]]}"#).is_err());
    }

    #[test]
    fn standardizes() {
        let o = Observations::new(1, vec![vec![1.0, 3.0], vec![5.0, 7.0]]).unwrap();
        let s = o.standardized();
        let (m, v) = s.mean_and_variance();
        assert!(m[0].abs() < 1e-12 && (v[0] - 1.0).abs() < 1e-12);
    }
}
