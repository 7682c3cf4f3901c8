//! The bus runner (feature `service`): for each replicate it starts the real service
//! binaries (sim, controller, tactile, grasp) on an isolated loopback bus, drives the
//! protocol by bus messages only (wrist profile, task goals), records the object's pose in
//! the hand frame, the ground-truth contacts, the controller's telemetry and the grasp plans,
//! judges the trial and stops everything.

mod binaries;
mod cell;
mod error;
pub mod gaiting;
pub mod gaiting_run;
mod hand_over_grasp;
mod lab_bus;
pub mod observe;
mod progress;
mod runner;
mod stack;
mod trial_run;

pub use binaries::Binaries;
pub use error::RunError;
pub use hand_over_grasp::HandOverGrasp;
pub use observe::Observer;
pub use runner::{LabOptions, RunOutcome, run};
pub use stack::{Stepping, alive_names};
pub use trial_run::TrialSpec;
