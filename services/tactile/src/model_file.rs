//! A trained model on disk: `<name>.safetensors` (tch VarStore: weights and the input
//! normalisation) next to `<name>.json` (metadata: architecture, normalisation, data hash,
//! metrics, date).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::dataset::{Dataset, EpisodeOptions, csv_file_sha256, retare_per_episode};
use crate::network::{Architecture, ContactNormalNet};
use crate::normalization::InputNormalization;
use crate::report::TrainReport;
use crate::{ELECTRODE_COUNT, TactileError};

/// Metadata JSON of a saved model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelMetadata {
    /// The file format's name and version (`handsync-tactile/1`).
    pub format: String,
    /// The network's shape.
    pub architecture: Architecture,
    /// How the inputs were normalised.
    pub normalization: InputNormalization,
    /// File name of the weights, next to the JSON.
    pub weights: String,
    /// SHA-256 of the weights file (hex).
    pub weights_sha256: String,
    /// Where the training data came from.
    pub data_source: String,
    /// SHA-256 of the training data (hex).
    pub data_sha256: String,
    /// Whether the training data were SYNTHETIC.
    pub synthetic_data: bool,
    /// UTC, ISO 8601.
    pub created_utc: String,
    /// Resting electrode values (ρ with no contact) the inputs were centred by, when known
    /// (synthetic data: the forward model's baselines); the service tares from it.
    pub electrode_rest: Option<Vec<f32>>,
    /// Resting fluid pressure, when known.
    pub pressure_rest: Option<f64>,
    /// Set when the training inputs were re-tared per contact episode (a recording without
    /// resting rows): a recording is evaluated the same way ([`SavedModel::inputs`]).
    #[serde(default)]
    pub retare: Option<EpisodeOptions>,
    /// The training report, when the model was trained with one.
    pub report: Option<TrainReport>,
}

/// A model loaded from disk.
#[derive(Debug)]
pub struct SavedModel {
    /// The network.
    pub net: ContactNormalNet,
    /// Its metadata.
    pub metadata: ModelMetadata,
}

/// Current UTC time as `YYYY-MM-DDTHH:MM:SSZ` (no calendar crate needed).
pub(crate) fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() as i64);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // civil-from-days (H. Hinnant)
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

impl SavedModel {
    /// `data`'s samples as this model's inputs: re-tared per contact episode when it was
    /// trained that way ([`ModelMetadata::retare`]), else as they are.
    pub fn inputs(&self, data: &Dataset) -> Result<Vec<crate::Sample>, TactileError> {
        match &self.metadata.retare {
            Some(episodes) => retare_per_episode(&data.samples, episodes),
            None => Ok(data.samples.clone()),
        }
    }

    /// Writes `<dir>/<name>.safetensors` and `<dir>/<name>.json`; returns the JSON's path.
    pub fn save(
        net: &ContactNormalNet,
        dir: &Path,
        name: &str,
        report: Option<&TrainReport>,
        data: (&str, &str, bool),
        rest: (Option<Vec<f32>>, Option<f64>),
    ) -> Result<PathBuf, TactileError> {
        std::fs::create_dir_all(dir).map_err(|source| TactileError::Io {
            path: dir.display().to_string(),
            source,
        })?;
        let weights = format!("{name}.safetensors");
        let weights_path = dir.join(&weights);
        net.var_store().save(&weights_path)?;
        let metadata = ModelMetadata {
            format: "handsync-tactile/1".into(),
            architecture: net.architecture(),
            normalization: net.normalization()?,
            weights_sha256: csv_file_sha256(&weights_path)?,
            weights,
            data_source: data.0.to_string(),
            data_sha256: data.1.to_string(),
            synthetic_data: data.2,
            created_utc: utc_now(),
            electrode_rest: rest.0,
            pressure_rest: rest.1,
            retare: report.and_then(|r| r.options.retare),
            report: report.cloned(),
        };
        let json_path = dir.join(format!("{name}.json"));
        let text = serde_json::to_string_pretty(&metadata).map_err(|e| TactileError::Metadata {
            path: json_path.display().to_string(),
            message: e.to_string(),
        })?;
        std::fs::write(&json_path, text + "\n").map_err(|source| TactileError::Io {
            path: json_path.display().to_string(),
            source,
        })?;
        Ok(json_path)
    }

    /// Loads from the metadata JSON (the weights file is found next to it and its hash checked).
    pub fn load(json_path: &Path) -> Result<SavedModel, TactileError> {
        let bad = |message: String| TactileError::Metadata {
            path: json_path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(json_path).map_err(|source| TactileError::Io {
            path: json_path.display().to_string(),
            source,
        })?;
        let metadata: ModelMetadata =
            serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        metadata.normalization.validate()?;
        if let Some(rest) = &metadata.electrode_rest
            && (rest.len() != ELECTRODE_COUNT || rest.iter().any(|v| !v.is_finite()))
        {
            return Err(bad(format!(
                "electrode_rest must be {ELECTRODE_COUNT} finite values"
            )));
        }
        let weights_path = json_path
            .parent()
            .unwrap_or(Path::new("."))
            .join(&metadata.weights);
        let sha = csv_file_sha256(&weights_path)?;
        if sha != metadata.weights_sha256 {
            return Err(bad(format!(
                "{} has sha256 {sha}, metadata says {}",
                weights_path.display(),
                metadata.weights_sha256
            )));
        }
        let mut net = ContactNormalNet::new(metadata.architecture, &metadata.normalization)?;
        net.var_store_mut().load(&weights_path)?;
        Ok(SavedModel { net, metadata })
    }
}
