//! handsync-segmenter: learning finger gaiting from human demonstration (the paper's
//! Appendix D and Section VII-D).
//!
//! * [`StickyHdpHmm`]: the weak-limit sticky HDP-HMM blocked Gibbs sampler (Fox et al. 2011,
//!   the paper's ref. \[53\]) with full-covariance Gaussian emissions under an NIW prior, or
//!   switching VAR(r) emissions under an MNIW prior (the sticky HDP-AR-HMM, [`EmissionModel`]);
//! * [`run_trial`] / [`run_protocol`]: the paper's protocol of many independent trials, the
//!   best by joint log-likelihood kept;
//! * [`hamming_error`]: accuracy against known labels after optimal label matching;
//! * [`Demonstration`]: the demonstration file format (see `README.md`), [`process_demonstration`]
//!   to ψ = [ω₁, p₁, …, ω₄, p₄], and [`SyntheticGaiting`], labelled synthetic finger gaiting;
//! * [`build_plan`] / [`TaskPlan`]: finger roles, attractors and object velocity per segment;
//! * [`segment`]: all of it, for the CLI and the service.

#![warn(missing_docs)]
// Index loops mirror the per-element formulas of the paper and of Fox et al.; iterator
// chains over several parallel arrays would obscure them.
#![allow(clippy::needless_range_loop)]

mod demo;
mod error;
mod hamming;
mod hmm;
mod outcome;
mod persist;
mod plan;
mod segment;

pub use demo::format::{Demonstration, FINGERS, MocapSample, PressureSample};
pub use demo::observation::{
    ObservationSettings, PSI_DIM, ProcessedDemonstration, process_demonstration,
};
pub use demo::synthetic::{
    CONTRIBUTING, INDEX_UPDATING, SEGMENT_NAMES, SyntheticGaiting, THUMB_UPDATING,
};
pub use error::{Result, SegmenterError};
pub use hamming::{hamming_error, match_labels, max_weight_assignment};
pub use hmm::kernel::Isa;
pub use hmm::known_hmm::{GaussianHmm, SwitchingVar};
pub use hmm::mniw::{ArSample, MniwPrior, sample_mniw_posterior};
pub use hmm::niw::{GaussianSample, sample_niw_posterior};
pub use hmm::observations::Observations;
pub use hmm::protocol::{Progress, ProtocolOutcome, ProtocolSettings, run_protocol, select_best};
pub use hmm::sampler::{
    ChainRng, MAX_SAMPLER_BYTES, MAX_SAMPLES_X_DIM, StickyHdpHmm, SweepStats, check_size,
    check_size_for, memory_estimate, memory_estimate_for, trial_rng,
};
pub use hmm::settings::{
    ConcentrationPriors, Concentrations, EmissionModel, EmissionPrior, MAX_AR_ORDER, NiwPrior,
    SamplerSettings,
};
pub use hmm::trial::{TrialResult, TrialRunner, run_trial};
pub use outcome::JobOutcome;
pub use persist::write_atomically;
pub use plan::{
    AttractorFrame, AttractorRule, FingerRole, PlanSegment, PlanSettings, SegmentRun, TaskPlan,
    build_plan, merge_minor_states, merge_short_runs, segment_sequences,
};
pub use segment::{
    SegmentRoles, SegmentSettings, SegmentationOutcome, observations_of, segment, segment_processed,
};
