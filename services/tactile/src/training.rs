//! Fitting f_NN with Adam on the mean absolute angle between n̂ᴮ and the label (Table IV's own
//! metric, so the loss is what the report measures). The angle is atan2(‖a×b‖, a·b), whose
//! gradient stays bounded near 0 (unlike acos).

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use tch::{Kind, Tensor, nn, nn::OptimizerConfig};

use crate::dataset::Sample;
use crate::metrics::angle_deg;
use crate::network::{Architecture, ContactNormalNet, NormalModel};
use crate::normalization::InputNormalization;
use crate::{ELECTRODE_COUNT, TactileError};

/// Optimiser settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FitOptions {
    pub epochs: usize,
    pub batch_size: usize,
    /// Adam learning rate; it is halved at 50 %, 75 % and 90 % of the epochs.
    pub learning_rate: f64,
    pub weight_decay: f64,
    pub seed: u64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            epochs: 60,
            batch_size: 128,
            learning_rate: 2e-3,
            weight_decay: 0.0,
            seed: 0,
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

/// Mean absolute angle (radians) between the rows of unit `pred` and `target`.
fn angle_loss(pred: &Tensor, target: &Tensor) -> Tensor {
    let dot = (pred * target).sum_dim_intlist([1i64].as_slice(), false, Kind::Float);
    let cross = pred.linalg_cross(target, 1);
    let sin =
        ((&cross * &cross).sum_dim_intlist([1i64].as_slice(), false, Kind::Float) + 1e-12).sqrt();
    sin.atan2(&dot).mean(Kind::Float)
}

/// Trains a network of `architecture` on `train` (normalisation fitted on `train`), calling
/// `on_epoch(epoch)` after each epoch (progress bars).
pub fn fit(
    architecture: Architecture,
    train: &[Sample],
    options: &FitOptions,
    mut on_epoch: impl FnMut(usize),
) -> Result<ContactNormalNet, TactileError> {
    if train.len() < 2 {
        return Err(TactileError::TooSmall(format!(
            "{} training samples",
            train.len()
        )));
    }
    if options.batch_size == 0 || options.epochs == 0 {
        return Err(TactileError::Invalid(
            "epochs and batch size must be > 0".into(),
        ));
    }
    tch::manual_seed(options.seed as i64);
    let normalization = InputNormalization::fit(train)?;
    let net = ContactNormalNet::new(architecture, &normalization)?;
    let mut opt = nn::Adam {
        wd: options.weight_decay,
        ..Default::default()
    }
    .build(net.var_store(), options.learning_rate)?;
    let (x, y) = tensors(train);
    let mut order: Vec<i64> = (0..train.len() as i64).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    for epoch in 0..options.epochs {
        let progress = epoch as f64 / options.epochs as f64;
        let halvings = [0.5, 0.75, 0.9].iter().filter(|&&m| progress >= m).count();
        opt.set_lr(options.learning_rate / f64::from(1u32 << halvings));
        order.shuffle(&mut rng);
        for chunk in order.chunks(options.batch_size) {
            let idx = Tensor::from_slice(chunk);
            let xb = x.index_select(0, &idx);
            let yb = y.index_select(0, &idx);
            let loss = angle_loss(&net.forward(&xb), &yb);
            opt.backward_step(&loss);
        }
        on_epoch(epoch);
    }
    Ok(net)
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
