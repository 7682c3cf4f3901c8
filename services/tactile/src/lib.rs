//! handsync-tactile: BioTac electrode impedances ρ ∈ ℝ¹⁹ → contact normal n̂ (Appendix C) and
//! the contact frame {C_i} = {n̂_i, t̂_i, ô_i} in the palm frame (Section VI-A6, Eq. 28).
//!
//! - [`dataset`]: CSV loaders (electrodes + unit normal, or the paper's raw form with fingertip
//!   and contact-plane quaternions), bad rows reported by line; a SYNTHETIC generator from the
//!   hand crate's BioTac forward model.
//! - [`ContactNormalNet`]: the paper's network family (fully connected, ReLU, unit-length
//!   output) on tch/libtorch, with its [`InputNormalization`]; [`train_report`] runs the
//!   Table IV protocol (75/25 random split × 20 folds, plus a blocked split) and saves the model.
//! - [`TorchScriptModel`]: a module exported from PyTorch (`torch.jit.save`), loaded with
//!   `tch::CModule`.
//! - [`InputTransform`]: what of a reading the network sees (as is, or divided by its norm so a
//!   firmer press of the same contact looks the same), saved with the model.
//! - [`ContactEstimator`]: per-finger tare, contact detection, input checks and Eq. 28.
//! - [`evaluate`]: a saved model's angle errors on any recording ([`ErrorSummary`]: mean, sd,
//!   median, p90; [`Histogram`], drawn by `write_histogram_png` with the `plot` feature).
//!
//! Nothing here uses the bus; the `handsync-tactile` binary wires it to zenoh.

#![warn(missing_docs)]

/// Training data: electrode readings paired with contact normals (Appendix C's 𝒟).
pub mod dataset;
mod error;
mod estimator;
mod evaluation;
mod fit_choices;
mod frame;
mod input_transform;
mod metrics;
mod model_file;
mod network;
mod normalization;
mod report;
mod splits;
mod torchscript;
pub(crate) mod training;

pub use dataset::{BadRow, Dataset, LoadOptions, Sample};
pub use error::TactileError;
pub use estimator::{ContactEstimate, ContactEstimator, EstimatorConfig, Rejection};
#[cfg(feature = "plot")]
pub use evaluation::write_histogram_png;
pub use evaluation::{ErrorSummary, Evaluation, Histogram, evaluate, quantile};
pub use fit_choices::{Loss, Standardise};
pub use frame::{ContactFrameEstimate, contact_frame_in_palm, contact_point_on_capsule};
pub use input_transform::{InputTransform, MIN_NORM};
pub use metrics::{MeanStd, angle_deg};
pub use model_file::{ModelMetadata, SavedModel};
pub use network::{Architecture, ContactNormalNet, NormalModel};
pub use normalization::InputNormalization;
pub use report::{GridRow, SplitReport, TrainOptions, TrainReport, train_report};
pub use splits::{Split, blocked_splits, random_splits};
pub use torchscript::TorchScriptModel;
pub use training::{FitOptions, angle_errors, fit, mean_angle_error};

/// Electrodes of a BioTac.
pub const ELECTRODE_COUNT: usize = 19;
