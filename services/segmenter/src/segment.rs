//! The library's entry point for the CLI and the service: demonstrations in, number of
//! states, segmentation, accuracy, finger roles and the task plan out.

use std::sync::atomic::AtomicBool;

use crate::demo::format::Demonstration;
use crate::demo::observation::{
    ObservationSettings, PSI_DIM, ProcessedDemonstration, process_demonstration,
};
use crate::error::{Result, SegmenterError};
use crate::hamming::{hamming_error, match_labels};
use crate::hmm::observations::Observations;
use crate::hmm::protocol::{Progress, ProtocolSettings, run_protocol};
use crate::hmm::settings::{EmissionPrior, SamplerSettings};
use crate::plan::{FingerRole, PlanSettings, TaskPlan, build_plan, segment_sequences};

/// Everything `segment` needs.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SegmentSettings {
    /// Resampling and differentiation.
    pub observation: ObservationSettings,
    /// The sticky HDP-HMM.
    pub sampler: SamplerSettings,
    /// Trials, seed, threads.
    pub protocol: ProtocolSettings,
    /// Roles and attractors.
    pub plan: PlanSettings,
}

impl Default for SegmentSettings {
    /// ψ at 50 Hz (the pressure rate: at 250 Hz the smooth, 5× oversampled signals violate the
    /// HMM's independent-emission assumption and the sampler splits every motion into phases),
    /// the paper's 100 trials × 2,000 sweeps, L = 20, concentrations resampled from
    /// α = γ = 6, κ = 50, and an emission prior of ν₀ = d + 51 degrees of freedom around half
    /// the (standardised) data variance — a segment is a broad behaviour, not a fine cluster.
    fn default() -> Self {
        let sampler = SamplerSettings {
            emission_prior: EmissionPrior::FromData {
                kappa0: 0.25,
                covariance_fraction: 0.5,
                dof_extra: 50.0,
            },
            ..SamplerSettings::default()
        };
        Self {
            observation: ObservationSettings::default(),
            sampler,
            protocol: ProtocolSettings::default(),
            plan: PlanSettings::default(),
        }
    }
}

/// Roles of one segment, with the true label it matches when labels are known.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SegmentRoles {
    /// Segment index in the plan.
    pub segment: usize,
    /// HMM state.
    pub state: usize,
    /// ℓ_i(s).
    pub roles: [FingerRole; 4],
    /// The ground-truth label this segment's state maps to (optimal matching), if known.
    pub matched_label: Option<usize>,
}

/// Result of [`segment`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SegmentationOutcome {
    /// Segments found: states covering at least `plan.min_state_fraction` of the steps, in a
    /// run at least `plan.min_run_s` long.
    pub num_states: usize,
    /// Distinct states in the best sample, including short-lived ones.
    pub states_used: usize,
    /// The best sample's state sequences, one per demonstration.
    pub state_sequences: Vec<Vec<usize>>,
    /// The same with minor states merged into the preceding segment.
    pub merged_sequences: Vec<Vec<usize>>,
    /// Joint log-likelihood of the best sample and its trial.
    pub log_likelihood: f64,
    /// The trial it came from.
    pub best_trial: u32,
    /// (trial, joint log-likelihood, states used) of every trial.
    pub trials: Vec<(u32, f64, usize)>,
    /// Hamming error of `state_sequences` after optimal label matching, if labels are known.
    pub hamming: Option<f64>,
    /// Hamming error of `merged_sequences`, if labels are known.
    pub hamming_merged: Option<f64>,
    /// Finger roles per segment.
    pub roles: Vec<SegmentRoles>,
    /// The task plan.
    pub plan: TaskPlan,
}

/// ψ of every demonstration as sampler observations, standardised per dimension (zero mean,
/// unit variance over all demonstrations) so one emission prior fits angular velocities and
/// pressures alike.
pub fn observations_of(demos: &[ProcessedDemonstration]) -> Result<Observations> {
    Ok(Observations::new(PSI_DIM, demos.iter().map(|d| d.psi()).collect())?.standardized())
}

/// Segments demonstrations: ψ, the protocol of trials, the best sample, accuracy (if every
/// demonstration is labelled), roles and the plan.
pub fn segment(
    demos: &[Demonstration],
    settings: &SegmentSettings,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
) -> Result<SegmentationOutcome> {
    if demos.is_empty() {
        return Err(SegmenterError::InvalidObservations(
            "no demonstrations".into(),
        ));
    }
    let processed = demos
        .iter()
        .map(|d| process_demonstration(d, &settings.observation))
        .collect::<Result<Vec<_>>>()?;
    segment_processed(&processed, settings, progress, cancel)
}

/// [`segment`] on already processed demonstrations.
pub fn segment_processed(
    processed: &[ProcessedDemonstration],
    settings: &SegmentSettings,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
) -> Result<SegmentationOutcome> {
    let obs = observations_of(processed)?;
    let outcome = run_protocol(
        &obs,
        &settings.sampler,
        &settings.protocol,
        progress,
        cancel,
    )?;
    let best = outcome.best;
    let rates: Vec<f64> = processed.iter().map(|d| d.rate_hz).collect();
    let (merged, kept) = segment_sequences(&best.state_sequences, Some(&rates), &settings.plan);
    let plan = build_plan(processed, &best.state_sequences, &settings.plan)?;
    let truth: Option<Vec<Vec<usize>>> = processed.iter().map(|d| d.labels.clone()).collect();
    let (hamming, hamming_merged, matching) = match &truth {
        Some(t) => (
            hamming_error(&best.state_sequences, t),
            hamming_error(&merged, t),
            Some(match_labels(&merged, t)),
        ),
        None => (None, None, None),
    };
    let roles = plan
        .segments
        .iter()
        .enumerate()
        .map(|(i, s)| SegmentRoles {
            segment: i,
            state: s.state,
            roles: s.roles,
            matched_label: matching
                .as_ref()
                .and_then(|m| m.get(s.state).copied().flatten()),
        })
        .collect();
    Ok(SegmentationOutcome {
        num_states: kept.len(),
        states_used: best.states_used,
        state_sequences: best.state_sequences,
        merged_sequences: merged,
        log_likelihood: best.joint_log_likelihood,
        best_trial: best.trial,
        trials: outcome.trials,
        hamming,
        hamming_merged,
        roles,
        plan,
    })
}
