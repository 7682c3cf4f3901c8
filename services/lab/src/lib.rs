//! The paper's grasp and manipulation experiments (Khadivar & Billard, Section VII-B and
//! VII-C) as reproducible runs against the real services.
//!
//! The library core has no bus: what an experiment is (objects, tasks, timings —
//! [`protocol`]), how replicates differ ([`variation`]), what counts as a success
//! ([`criteria`]), the steady-state tracking error of an in-hand motion ([`tracking`]),
//! statistics ([`stats`]), and the outputs: CSV of every trial ([`csv`]), the Markdown
//! tables next to the paper's numbers ([`tables`], [`paper`]), the figures ([`plots`]) and
//! the report ([`report`]). The `service` feature adds [`service`]: the runner that starts
//! the service binaries on an isolated loopback bus and drives each trial by bus messages.

#![warn(missing_docs)]

pub mod criteria;
pub mod csv;
pub mod error;
pub mod gaiting;
pub mod paper;
pub mod plots;
pub mod protocol;
pub mod report;
pub mod schedule;
pub mod stats;
pub mod tables;
pub mod tracking;
pub mod trial;
pub mod variation;

#[cfg(feature = "service")]
pub mod service;

pub use criteria::{GraspCriteria, GraspJudge, Verdict};
pub use error::LabError;
pub use protocol::{Controller, Experiment, InHandTask, LabObject, Protocol, palm_axis};
pub use trial::{PoseSample, TrialResult};
pub use variation::Variation;
