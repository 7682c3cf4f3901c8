//! A finished segmentation job as the service persists it (`<plans-dir>/<job_id>.json`) and
//! as a client (e.g. `handsync lab finger-gaiting`) reads it back.

use crate::error::{Result, SegmenterError};
use crate::hmm::settings::EmissionModel;
use crate::plan::TaskPlan;

/// A finished job, as persisted under `<plans-dir>/<job_id>.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JobOutcome {
    /// The job's id (its file name).
    pub job_id: String,
    /// Segments: states covering at least the plan's minimum fraction of the steps.
    pub num_states: usize,
    /// Distinct states in the best trial's kept sample.
    pub states_used: usize,
    /// Joint log-likelihood of the best trial's kept sample.
    pub log_likelihood: f64,
    /// The best trial's index.
    pub best_trial: u32,
    /// (trial, joint log-likelihood, states used) of every trial, by trial index.
    pub trials: Vec<(u32, f64, usize)>,
    /// The best sample's state sequences, one per demonstration.
    pub state_sequences: Vec<Vec<usize>>,
    /// Hamming error after optimal label matching, when every demonstration was labelled.
    pub hamming: Option<f64>,
    /// The plan, when every demonstration carried kinematics.
    pub plan: Option<TaskPlan>,
    /// Clock of the first demonstration (Hz), for the plan's step indices.
    pub rate_hz: f64,
    /// The emission model the job ran with (absent in outcomes from before the field:
    /// Gaussian).
    #[serde(default)]
    pub emission: EmissionModel,
}

impl JobOutcome {
    /// Reads a persisted outcome.
    pub fn load_json(path: &std::path::Path) -> Result<JobOutcome> {
        let text = std::fs::read_to_string(path).map_err(|source| SegmenterError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(serde_json::from_str(&text)?)
    }
}
