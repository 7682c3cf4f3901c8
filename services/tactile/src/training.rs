//! Fitting f_NN with Adam on the mean absolute angle between n̂ᴮ and the label (Table IV's own
//! metric, so the loss is what the report measures). The angle is atan2(‖a×b‖, a·b), whose
//! gradient stays bounded near 0 (unlike acos).
//!
//! For generalisation to a session the network never saw (issue 19), [`FitOptions`] adds:
//! input augmentation redrawn for every batch (a per-sample gain on the electrodes, a baseline
//! offset per electrode in raw units, white noise in units of each electrode's spread), Adam's
//! weight decay, and early stopping on a blocked validation split (the last, contiguous part of
//! the training rows in time order: the weights of the epoch with the lowest validation error
//! are kept). An ensemble ([`Architecture::members`] > 1) trains its members together, each on
//! its own loss, on the same batches. [`FitOptions::input`] picks the per-sample input
//! transform (e.g. ρ/‖ρ‖₂, invariant to how hard the contact presses), applied after the
//! augmentation and recorded in the network's normalisation; [`FitOptions::standardise`] and
//! [`FitOptions::loss`] are training-only choices ([`crate::fit_choices`]).

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use tch::{Kind, Tensor, nn, nn::OptimizerConfig};

use crate::dataset::Sample;
use crate::fit_choices::{Loss, Standardise};
use crate::input_transform::InputTransform;
use crate::metrics::angle_deg;
use crate::network::{Architecture, ContactNormalNet, NormalModel};
use crate::normalization::InputNormalization;
use crate::{ELECTRODE_COUNT, TactileError};

/// Optimiser settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FitOptions {
    /// Passes over the training samples.
    pub epochs: usize,
    /// Samples per gradient step.
    pub batch_size: usize,
    /// Adam learning rate; it is halved at 50 %, 75 % and 90 % of the epochs.
    pub learning_rate: f64,
    /// Adam's weight decay (an L2 penalty on the weights).
    pub weight_decay: f64,
    /// Seed of the initialisation, the batches and the augmentation.
    pub seed: u64,
    /// Gain augmentation: each training sample's electrodes are scaled by 1 + N(0, gain_std²)
    /// (a firmer or lighter press of the same contact).
    #[serde(default)]
    pub gain_std: f64,
    /// Drift augmentation: each training sample gets a baseline offset N(0, drift_std²) per
    /// electrode, in raw units (the tare's error between sessions).
    #[serde(default)]
    pub drift_std: f64,
    /// Noise augmentation: white noise N(0, (noise_std·σₑ)²) per electrode e, σₑ that
    /// electrode's spread in the training set (its normalisation).
    #[serde(default)]
    pub noise_std: f64,
    /// Early stopping: this fraction of the training rows (the last ones, in the given order,
    /// which is time order: a blocked validation split) is held out, and the weights of the
    /// epoch with the lowest validation error are kept. 0: no validation, the last epoch's.
    #[serde(default)]
    pub validation_fraction: f64,
    /// The per-sample input transform before the standardisation (absent in older reports:
    /// [`InputTransform::Raw`]).
    #[serde(default)]
    pub input: InputTransform,
    /// How σ of the standardisation is fitted (absent in older reports: per feature).
    #[serde(default)]
    pub standardise: Standardise,
    /// The loss minimised (absent in older reports: the angle).
    #[serde(default)]
    pub loss: Loss,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            epochs: 60,
            batch_size: 128,
            learning_rate: 2e-3,
            weight_decay: 0.0,
            seed: 0,
            gain_std: 0.0,
            drift_std: 0.0,
            noise_std: 0.0,
            validation_fraction: 0.0,
            input: InputTransform::Raw,
            standardise: Standardise::PerFeature,
            loss: Loss::Angle,
        }
    }
}

fn tensors(samples: &[Sample]) -> (Tensor, Tensor) {
    let x: Vec<[f32; ELECTRODE_COUNT]> = samples.iter().map(|s| s.electrodes).collect();
    let y: Vec<f32> = samples.iter().flat_map(|s| s.normal).collect();
    (
        crate::network::input_tensor(&x),
        Tensor::from_slice(&y).view([samples.len() as i64, 3]),
    )
}

/// `xb` with the augmentation of `options` (see [`FitOptions`]); `spread` is (1 × 19).
fn augment(xb: &Tensor, options: &FitOptions, spread: &Tensor) -> Tensor {
    let (n, e) = (xb.size()[0], ELECTRODE_COUNT as i64);
    let opts = (Kind::Float, tch::Device::Cpu);
    // in place on the batch (a fresh tensor from index_select, used nowhere else)
    let mut x = xb.shallow_clone();
    if options.gain_std > 0.0 {
        x *= Tensor::randn([n, 1], opts) * options.gain_std + 1.0;
    }
    if options.drift_std > 0.0 {
        x += Tensor::randn([n, e], opts) * options.drift_std;
    }
    if options.noise_std > 0.0 {
        x += Tensor::randn([n, e], opts) * spread * options.noise_std;
    }
    x
}

fn check_options(options: &FitOptions) -> Result<(), TactileError> {
    if options.batch_size == 0 || options.epochs == 0 {
        return Err(TactileError::Invalid(
            "epochs and batch size must be > 0".into(),
        ));
    }
    let non_negative = [
        ("weight decay", options.weight_decay),
        ("gain std", options.gain_std),
        ("drift std", options.drift_std),
        ("noise std", options.noise_std),
    ];
    for (name, v) in non_negative {
        if !(v.is_finite() && v >= 0.0) {
            return Err(TactileError::Invalid(format!(
                "{name} must be finite and ≥ 0, got {v}"
            )));
        }
    }
    if !(0.0..0.9).contains(&options.validation_fraction) {
        return Err(TactileError::Invalid(format!(
            "validation fraction must be in [0, 0.9), got {}",
            options.validation_fraction
        )));
    }
    Ok(())
}

/// Trains a network of `architecture` on `train` (normalisation fitted on the rows it trains
/// on), calling `on_epoch(epoch)` after each epoch (progress bars). With
/// [`FitOptions::validation_fraction`] > 0 the last rows of `train` are the validation split.
pub fn fit(
    architecture: Architecture,
    train: &[Sample],
    options: &FitOptions,
    mut on_epoch: impl FnMut(usize),
) -> Result<ContactNormalNet, TactileError> {
    check_options(options)?;
    let n_val = (train.len() as f64 * options.validation_fraction).round() as usize;
    let (train, validation) = train.split_at(train.len() - n_val);
    if train.len() < 2 {
        return Err(TactileError::TooSmall(format!(
            "{} training samples",
            train.len()
        )));
    }
    tch::manual_seed(options.seed as i64);
    let mut normalization = InputNormalization::fit_transformed(train, options.input)?;
    if options.standardise == Standardise::Global {
        normalization = normalization.with_common_std();
    }
    // the noise augmentation's unit: each raw electrode's spread (before the transform)
    let raw_spread = if options.input == InputTransform::Raw {
        normalization.std.clone()
    } else {
        InputNormalization::fit(train)?.std
    };
    let net = ContactNormalNet::new(architecture, &normalization)?;
    let mut best = if validation.is_empty() {
        None
    } else {
        Some((
            f64::INFINITY,
            ContactNormalNet::new(architecture, &normalization)?,
        ))
    };
    let mut opt = nn::Adam {
        wd: options.weight_decay,
        ..Default::default()
    }
    .build(net.var_store(), options.learning_rate)?;
    let (x, y) = tensors(train);
    let spread = Tensor::from_slice(&raw_spread).view([1, ELECTRODE_COUNT as i64]);
    let mut order: Vec<i64> = (0..train.len() as i64).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    for epoch in 0..options.epochs {
        let progress = epoch as f64 / options.epochs as f64;
        let halvings = [0.5, 0.75, 0.9].iter().filter(|&&m| progress >= m).count();
        opt.set_lr(options.learning_rate / f64::from(1u32 << halvings));
        order.shuffle(&mut rng);
        for chunk in order.chunks(options.batch_size) {
            let idx = Tensor::from_slice(chunk);
            let xb = augment(&x.index_select(0, &idx), options, &spread);
            let yb = y.index_select(0, &idx);
            let loss = options.loss.of(&net.forward_members(&xb), &yb);
            opt.backward_step(&loss);
        }
        if let Some((best_error, best_net)) = best.as_mut() {
            let e = mean_angle_error(&net, validation)?;
            if e < *best_error {
                *best_error = e;
                best_net.var_store_mut().copy(net.var_store())?;
            }
        }
        on_epoch(epoch);
    }
    Ok(match best {
        Some((_, best_net)) => best_net,
        None => net,
    })
}

/// Absolute angle errors (degrees) of `model` on `samples`.
pub fn angle_errors(model: &dyn NormalModel, samples: &[Sample]) -> Result<Vec<f64>, TactileError> {
    let x: Vec<[f32; ELECTRODE_COUNT]> = samples.iter().map(|s| s.electrodes).collect();
    let mut out = vec![[0f32; 3]; samples.len()];
    if samples.is_empty() {
        return Ok(Vec::new());
    }
    model.predict_into(&x, &mut out)?;
    Ok(out
        .iter()
        .zip(samples)
        .map(|(p, s)| angle_deg(*p, s.normal))
        .collect())
}

/// Mean absolute angle error (degrees) of `model` on `samples`.
pub fn mean_angle_error(model: &dyn NormalModel, samples: &[Sample]) -> Result<f64, TactileError> {
    let e = angle_errors(model, samples)?;
    Ok(e.iter().sum::<f64>() / e.len().max(1) as f64)
}
