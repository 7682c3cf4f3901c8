//! The paper's protocol (Appendix D-3): many independent trials — the paper runs 100 trials
//! of 2,000 iterations — in parallel, keeping the best by joint log-likelihood.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use super::observations::Observations;
use super::settings::SamplerSettings;
use super::trial::{TrialResult, TrialRunner};
use crate::error::{Result, SegmenterError, invalid};

/// How many trials, from which seed, on how many threads.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ProtocolSettings {
    /// Independent trials (the paper: 100).
    pub trials: u32,
    /// Job seed; trial i uses [`crate::trial_rng`]`(seed, i)`.
    pub seed: u64,
    /// Worker threads; 0 = all available cores (capped at 256 and at the number of trials).
    pub threads: usize,
    /// An [`Progress::Iterations`] event is sent every this many sweeps of a trial.
    pub progress_every: usize,
}

impl Default for ProtocolSettings {
    fn default() -> Self {
        Self {
            trials: 100,
            seed: 0,
            threads: 0,
            progress_every: 100,
        }
    }
}

/// Progress of a running protocol.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// A trial's sweeps so far.
    Iterations {
        /// The trial's index.
        trial: u32,
        /// Sweeps done.
        done: usize,
        /// Sweeps of the trial.
        of: usize,
    },
    /// A trial finished.
    TrialDone {
        /// The trial's index.
        trial: u32,
        /// ln p(y, z | π, θ) of its kept sample (what selects the best trial).
        joint_log_likelihood: f64,
        /// Distinct states in its kept sample.
        states_used: usize,
        /// Trials finished so far.
        finished: u32,
        /// Trials of the protocol.
        of: u32,
    },
}

/// The protocol's result.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ProtocolOutcome {
    /// The best trial.
    pub best: TrialResult,
    /// (trial, joint log-likelihood, states used) of every trial, by trial index.
    pub trials: Vec<(u32, f64, usize)>,
}

/// The best of a set of trial results: highest joint log-likelihood, ties to the lowest trial
/// index, so the choice does not depend on the order results arrive in.
pub fn select_best(results: impl IntoIterator<Item = TrialResult>) -> Option<TrialResult> {
    results.into_iter().reduce(|a, b| {
        let better = b.joint_log_likelihood > a.joint_log_likelihood
            || (b.joint_log_likelihood == a.joint_log_likelihood && b.trial < a.trial);
        if better { b } else { a }
    })
}

/// Runs `protocol.trials` trials over a thread pool and keeps the best. `progress` is called
/// from the worker threads; `cancel` stops every trial at its next sweep.
pub fn run_protocol(
    data: &Observations,
    settings: &SamplerSettings,
    protocol: &ProtocolSettings,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
) -> Result<ProtocolOutcome> {
    if protocol.trials == 0 {
        return Err(invalid("trials", "must be at least 1"));
    }
    settings.validate(data.dim())?;
    let threads = if protocol.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        protocol.threads
    }
    .min(protocol.trials as usize)
    .clamp(1, 256);
    let every = protocol.progress_every.max(1);
    let next = AtomicU32::new(0);
    let finished = AtomicU32::new(0);
    let stop = AtomicBool::new(false);
    let results: Mutex<Vec<TrialResult>> = Mutex::new(Vec::new());
    let first_error: Mutex<Option<SegmenterError>> = Mutex::new(None);
    let fail = |e: SegmenterError| {
        stop.store(true, Ordering::Relaxed);
        if let Ok(mut slot) = first_error.lock() {
            slot.get_or_insert(e);
        }
    };
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                let mut runner = match TrialRunner::new(data, settings) {
                    Ok(r) => r,
                    Err(e) => return fail(e),
                };
                loop {
                    if stop.load(Ordering::Relaxed) {
                        return;
                    }
                    let trial = next.fetch_add(1, Ordering::Relaxed);
                    if trial >= protocol.trials {
                        return;
                    }
                    let of = settings.iterations;
                    let mut on_iter = |done: usize| {
                        if done.is_multiple_of(every) || done == of {
                            progress(Progress::Iterations { trial, done, of });
                        }
                    };
                    match runner.run(protocol.seed, trial, &mut on_iter, cancel) {
                        Ok(r) => {
                            let done = finished.fetch_add(1, Ordering::Relaxed) + 1;
                            progress(Progress::TrialDone {
                                trial,
                                joint_log_likelihood: r.joint_log_likelihood,
                                states_used: r.states_used,
                                finished: done,
                                of: protocol.trials,
                            });
                            match results.lock() {
                                Ok(mut v) => v.push(r),
                                Err(_) => {
                                    return fail(SegmenterError::Numerical(
                                        "result store poisoned".into(),
                                    ));
                                }
                            }
                        }
                        Err(e) => return fail(e),
                    }
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().ok().flatten() {
        return Err(e);
    }
    if cancel.load(Ordering::Relaxed) {
        return Err(SegmenterError::Cancelled);
    }
    let mut all = results
        .into_inner()
        .map_err(|_| SegmenterError::Numerical("result store poisoned".into()))?;
    all.sort_by_key(|r| r.trial);
    let trials = all
        .iter()
        .map(|r| (r.trial, r.joint_log_likelihood, r.states_used))
        .collect();
    let best = select_best(all).ok_or_else(|| SegmenterError::Numerical("no trial ran".into()))?;
    Ok(ProtocolOutcome { best, trials })
}
