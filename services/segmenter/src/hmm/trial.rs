//! One trial of the paper's protocol: one chain from its own seed, keeping its best sample.
//!
//! A trial is fully determined by (data, settings, job seed, trial index): it can be run on
//! any worker, and a lost one re-run elsewhere, with the same result.

use std::sync::atomic::{AtomicBool, Ordering};

use super::observations::Observations;
use super::sampler::{StickyHdpHmm, trial_rng};
use super::settings::SamplerSettings;
use crate::error::{Result, SegmenterError};

/// The best sample of one trial.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrialResult {
    /// Trial index within the job.
    pub trial: u32,
    /// The job seed the trial's generator was derived from.
    pub job_seed: u64,
    /// ln p(y, z | β, α, κ) of the kept sample (the selection criterion; see
    /// [`crate::SweepStats::joint_log_likelihood`]).
    pub joint_log_likelihood: f64,
    /// ln p(y, z | π, θ) of the kept sample.
    pub conditional_log_likelihood: f64,
    /// ln p(y | π, θ) of the kept sample.
    pub marginal_log_likelihood: f64,
    /// Sweep (1-based) at which the kept sample was drawn.
    pub best_iteration: usize,
    /// Sweeps run.
    pub iterations: usize,
    /// Number of distinct states in the kept sample.
    pub states_used: usize,
    /// The kept state sequences, one per observation sequence.
    pub state_sequences: Vec<Vec<usize>>,
    /// α (the DP concentration of the transitions) when the kept sample was drawn.
    pub alpha: f64,
    /// γ (the top-level DP concentration), likewise.
    pub gamma: f64,
    /// κ (the self-transition stickiness), likewise.
    pub kappa: f64,
}

/// Runs trials on one set of buffers (a worker keeps one and reuses it for every trial).
pub struct TrialRunner {
    sampler: StickyHdpHmm,
    settings: SamplerSettings,
    best_z: Vec<usize>,
}

impl TrialRunner {
    /// Allocates the sampler for `data` and `settings`.
    pub fn new(data: &Observations, settings: &SamplerSettings) -> Result<Self> {
        let sampler = StickyHdpHmm::new(data, settings)?;
        let n = sampler.states().len();
        Ok(Self {
            sampler,
            settings: settings.clone(),
            best_z: vec![0; n],
        })
    }

    /// Runs trial `trial` of job `job_seed`: `settings.iterations` sweeps, keeping the sample
    /// of highest joint log-likelihood among sweeps after `settings.burn_in`. Calls
    /// `on_iteration(done)` after each sweep and stops with [`SegmenterError::Cancelled`] once
    /// `cancel` is set.
    pub fn run(
        &mut self,
        job_seed: u64,
        trial: u32,
        on_iteration: &mut dyn FnMut(usize),
        cancel: &AtomicBool,
    ) -> Result<TrialResult> {
        self.sampler.start(trial_rng(job_seed, trial))?;
        let mut best: Option<super::sampler::SweepStats> = None;
        for it in 0..self.settings.iterations {
            if cancel.load(Ordering::Relaxed) {
                return Err(SegmenterError::Cancelled);
            }
            let stats = self.sampler.step()?;
            if !stats.joint_log_likelihood.is_finite() {
                return Err(SegmenterError::Numerical(format!(
                    "trial {trial}, sweep {}: joint log-likelihood {}",
                    stats.iteration, stats.joint_log_likelihood
                )));
            }
            if it >= self.settings.burn_in
                && best.is_none_or(|b| stats.joint_log_likelihood > b.joint_log_likelihood)
            {
                best = Some(stats);
                self.best_z.copy_from_slice(self.sampler.states());
            }
            on_iteration(it + 1);
        }
        let best = best.ok_or_else(|| SegmenterError::Numerical("no sample kept".into()))?;
        let off = self.sampler.offsets();
        let state_sequences = (0..off.len() - 1)
            .map(|s| self.best_z[off[s]..off[s + 1]].to_vec())
            .collect();
        Ok(TrialResult {
            trial,
            job_seed,
            joint_log_likelihood: best.joint_log_likelihood,
            conditional_log_likelihood: best.conditional_log_likelihood,
            marginal_log_likelihood: best.marginal_log_likelihood,
            best_iteration: best.iteration,
            iterations: self.settings.iterations,
            states_used: best.states_used,
            state_sequences,
            alpha: best.alpha,
            gamma: best.gamma,
            kappa: best.kappa,
        })
    }
}

/// Runs one trial from scratch (allocating its own sampler): the unit a distributed service
/// ships to a worker.
pub fn run_trial(
    data: &Observations,
    settings: &SamplerSettings,
    job_seed: u64,
    trial: u32,
    on_iteration: &mut dyn FnMut(usize),
    cancel: &AtomicBool,
) -> Result<TrialResult> {
    TrialRunner::new(data, settings)?.run(job_seed, trial, on_iteration, cancel)
}
