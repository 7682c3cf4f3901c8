//! The contact-normal network f_NN (Appendix C): fully connected, ReLU hidden layers, a linear
//! 3-output layer normalised to unit length, n̂ᴮ = f_NN(ρ) / ‖f_NN(ρ)‖. The input normalisation
//! (μ, σ) lives in the same VarStore as non-trainable variables, so one `.safetensors` file
//! holds everything the network needs but the per-sample [`InputTransform`] (a choice, not a
//! tensor), which the metadata JSON records in its normalisation.
//!
//! An ensemble of K such networks ([`Architecture::members`] > 1) is stored stacked: layer k's
//! weights are one (K × fan-in × fan-out) tensor, so a batch of readings goes through all K
//! members in one batched matrix product per layer (three products for 2 hidden layers, the
//! same count as a single network); the members' unit normals are averaged and re-normalised.

use serde::{Deserialize, Serialize};
use tch::nn::{self, Module};
use tch::{Device, Kind, Tensor};

use crate::input_transform::InputTransform;
use crate::normalization::InputNormalization;
use crate::{ELECTRODE_COUNT, TactileError};

fn one() -> usize {
    1
}

fn is_one(v: &usize) -> bool {
    *v == 1
}

/// Hidden layers × neurons per layer (Table IV selected 2 × 200 by grid search), and how many
/// such networks are averaged (1: the paper's single network).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Architecture {
    /// Hidden layers.
    pub hidden_layers: usize,
    /// Neurons per hidden layer.
    pub width: usize,
    /// Ensemble members (independently initialised networks, trained together on the same
    /// batches, their unit normals averaged).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub members: usize,
}

impl Architecture {
    /// The paper's selection (Table IV).
    pub const PAPER: Architecture = Architecture {
        hidden_layers: 2,
        width: 200,
        members: 1,
    };

    /// `hidden_layers` × `width`, a single network.
    pub const fn single(hidden_layers: usize, width: usize) -> Architecture {
        Architecture {
            hidden_layers,
            width,
            members: 1,
        }
    }

    /// Trainable parameters (weights and biases) of all members, on the 19 electrodes (one
    /// more input per hidden neuron of the first layer with a log-norm transform).
    pub fn parameter_count(&self) -> usize {
        let mut n = 0;
        let mut fan_in = ELECTRODE_COUNT;
        for _ in 0..self.hidden_layers {
            n += fan_in * self.width + self.width;
            fan_in = self.width;
        }
        (n + fan_in * 3 + 3) * self.members
    }
}

impl std::fmt::Display for Architecture {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}×{}", self.hidden_layers, self.width)?;
        if self.members > 1 {
            write!(f, " ensemble of {}", self.members)?;
        }
        Ok(())
    }
}

/// Anything that maps electrode readings to unit normals in the sensor frame.
pub trait NormalModel {
    /// Unit normals for a batch of readings, written into `out` (same length as `electrodes`).
    fn predict_into(
        &self,
        electrodes: &[[f32; ELECTRODE_COUNT]],
        out: &mut [[f32; 3]],
    ) -> Result<(), TactileError>;

    /// One reading.
    fn predict(&self, electrodes: &[f32; ELECTRODE_COUNT]) -> Result<[f32; 3], TactileError> {
        let mut out = [[0f32; 3]; 1];
        self.predict_into(std::slice::from_ref(electrodes), &mut out)?;
        Ok(out[0])
    }
}

/// Rows of `electrodes` as an (n × 19) f32 tensor.
pub(crate) fn input_tensor(electrodes: &[[f32; ELECTRODE_COUNT]]) -> Tensor {
    let flat: &[f32] = electrodes.as_flattened();
    Tensor::from_slice(flat).view([electrodes.len() as i64, ELECTRODE_COUNT as i64])
}

/// Copies an (n × 3) tensor into `out`, checking its shape and values.
pub(crate) fn output_into(t: &Tensor, out: &mut [[f32; 3]]) -> Result<(), TactileError> {
    let size = t.size();
    if size != [out.len() as i64, 3] {
        return Err(TactileError::Invalid(format!(
            "model output has shape {size:?}, expected [{}, 3]",
            out.len()
        )));
    }
    let t = t.to_kind(Kind::Float).contiguous();
    let numel = out.len() * 3;
    t.f_copy_data(out.as_flattened_mut(), numel)?;
    if out.as_flattened().iter().any(|v| !v.is_finite()) {
        return Err(TactileError::Invalid("model output is not finite".into()));
    }
    Ok(())
}

/// Divides each row (last dimension) by its length (floored at 1e-12).
pub(crate) fn unit_rows(y: &Tensor) -> Tensor {
    let norm = (y * y)
        .sum_dim_intlist([-1i64].as_slice(), true, Kind::Float)
        .sqrt()
        .clamp_min(1e-12);
    y / norm
}

/// The layers: `nn::Linear` for one network (`l{k}.weight` is out × in, as PyTorch's), or
/// stacked (K × in × out weights, K × 1 × out biases) for an ensemble.
enum Layers {
    Single(Vec<nn::Linear>),
    Stacked(Vec<(Tensor, Tensor)>),
}

/// f_NN on tch: its VarStore (weights + normalisation) and layers.
pub struct ContactNormalNet {
    vs: nn::VarStore,
    layers: Layers,
    transform: InputTransform,
    mean: Tensor,
    std: Tensor,
    architecture: Architecture,
}

impl std::fmt::Debug for ContactNormalNet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ContactNormalNet")
            .field("architecture", &self.architecture)
            .finish_non_exhaustive()
    }
}

impl ContactNormalNet {
    /// A freshly initialised network (PyTorch's default init; seed with `tch::manual_seed`).
    pub fn new(
        architecture: Architecture,
        normalization: &InputNormalization,
    ) -> Result<ContactNormalNet, TactileError> {
        if architecture.hidden_layers == 0 || architecture.width == 0 || architecture.members == 0 {
            return Err(TactileError::Invalid(format!(
                "architecture {architecture} needs at least one hidden layer, neuron and member"
            )));
        }
        normalization.validate()?;
        let vs = nn::VarStore::new(Device::Cpu);
        let root = vs.root();
        let mut sizes = Vec::with_capacity(architecture.hidden_layers + 1);
        let features = normalization.transform.features() as i64;
        let mut fan_in = features;
        for _ in 0..architecture.hidden_layers {
            sizes.push((fan_in, architecture.width as i64));
            fan_in = architecture.width as i64;
        }
        sizes.push((fan_in, 3));
        let layers = if architecture.members == 1 {
            Layers::Single(
                sizes
                    .iter()
                    .enumerate()
                    .map(|(k, &(i, o))| {
                        nn::linear(&root / format!("l{k}"), i, o, Default::default())
                    })
                    .collect(),
            )
        } else {
            // PyTorch's nn.Linear initialisation, per member: U(−1/√fan_in, 1/√fan_in) for the
            // weights (kaiming_uniform with a = √5) and the biases.
            let m = architecture.members as i64;
            Layers::Stacked(
                sizes
                    .iter()
                    .enumerate()
                    .map(|(k, &(i, o))| {
                        let bound = 1.0 / (i as f64).sqrt();
                        let init = nn::Init::Uniform {
                            lo: -bound,
                            up: bound,
                        };
                        let p = &root / format!("l{k}");
                        (
                            p.var("weight", &[m, i, o], init),
                            p.var("bias", &[m, 1, o], init),
                        )
                    })
                    .collect(),
            )
        };
        let mut mean = root.zeros_no_train("norm_mean", &[features]);
        let mut std = root.ones_no_train("norm_std", &[features]);
        tch::no_grad(|| {
            mean.copy_(&Tensor::from_slice(&normalization.mean));
            std.copy_(&Tensor::from_slice(&normalization.std));
        });
        Ok(ContactNormalNet {
            vs,
            layers,
            transform: normalization.transform,
            mean,
            std,
            architecture,
        })
    }

    /// The network's shape.
    pub fn architecture(&self) -> Architecture {
        self.architecture
    }

    /// Its parameters.
    pub fn var_store(&self) -> &nn::VarStore {
        &self.vs
    }

    /// Its parameters, to train or load them.
    pub fn var_store_mut(&mut self) -> &mut nn::VarStore {
        &mut self.vs
    }

    /// The normalisation currently in the VarStore.
    pub fn normalization(&self) -> Result<InputNormalization, TactileError> {
        let f = self.transform.features();
        let get = |t: &Tensor| -> Result<Vec<f32>, TactileError> {
            let mut v = vec![0f32; f];
            t.f_copy_data(&mut v, f)?;
            Ok(v)
        };
        Ok(InputNormalization {
            transform: self.transform,
            mean: get(&self.mean)?,
            std: get(&self.std)?,
        })
    }

    /// The per-sample input transform the network was trained with.
    pub fn input_transform(&self) -> InputTransform {
        self.transform
    }

    /// Raw network output before unit normalisation, on an (n × 19) tensor of electrodes:
    /// (n × 3) for one network, (K × n × 3) for an ensemble of K.
    pub fn forward_raw(&self, xs: &Tensor) -> Tensor {
        self.forward_features(&self.transform.apply_tensor(xs))
    }

    /// The same on already transformed inputs (n × [`InputTransform::features`]).
    fn forward_features(&self, features: &Tensor) -> Tensor {
        let mut h = (features - &self.mean) / &self.std;
        match &self.layers {
            Layers::Single(layers) => {
                let last = layers.len() - 1;
                for (k, layer) in layers.iter().enumerate() {
                    h = layer.forward(&h);
                    if k < last {
                        h = h.relu();
                    }
                }
            }
            Layers::Stacked(layers) => {
                let last = layers.len() - 1;
                for (k, (w, b)) in layers.iter().enumerate() {
                    if h.dim() == 2 {
                        // every member sees the same readings: a view, no copy
                        let size = h.size();
                        h = h
                            .unsqueeze(0)
                            .expand([w.size()[0], size[0], size[1]], false);
                    }
                    // b + h·w for all K members in one batched product (K × n × out)
                    h = b.baddbmm(&h, w, 1.0, 1.0);
                    if k < last {
                        h = h.relu();
                    }
                }
            }
        }
        h
    }

    /// Each member's unit normals: (n × 3) for one network, (K × n × 3) for an ensemble (what
    /// training fits, member by member).
    pub fn forward_members(&self, xs: &Tensor) -> Tensor {
        unit_rows(&self.forward_raw(xs))
    }

    /// n̂ᴮ = f_NN(ρ)/‖f_NN(ρ)‖ on an (n × 19) tensor; for an ensemble, the members' unit
    /// normals averaged and re-normalised.
    pub fn forward(&self, xs: &Tensor) -> Tensor {
        self.combine(self.forward_members(xs))
    }

    /// The members' unit normals → the network's: the identity for one network, the
    /// re-normalised mean for an ensemble.
    fn combine(&self, y: Tensor) -> Tensor {
        match &self.layers {
            Layers::Single(_) => y,
            Layers::Stacked(_) => unit_rows(&y.mean_dim([0i64].as_slice(), false, Kind::Float)),
        }
    }

    /// Copies weights named like this net's (`l0.weight`, ..., `norm_mean`, `norm_std`) or like a
    /// PyTorch `nn.Sequential` export (`net.0.weight`, `net.2.weight`, ..., `mean`, `std`) from
    /// `named` into the VarStore.
    pub fn copy_from_named(&mut self, named: &[(String, Tensor)]) -> Result<(), TactileError> {
        let find = |names: &[String]| {
            named
                .iter()
                .find(|(n, _)| names.iter().any(|m| m == n))
                .map(|(_, t)| t)
        };
        let mut vars = self.vs.variables();
        let keys: Vec<String> = vars.keys().cloned().collect();
        tch::no_grad(|| -> Result<(), TactileError> {
            for key in keys {
                let alias: Vec<String> = match key.as_str() {
                    "norm_mean" => vec!["norm_mean".into(), "mean".into()],
                    "norm_std" => vec!["norm_std".into(), "std".into()],
                    k => {
                        let (layer, what) = k.split_once('.').unwrap_or((k, ""));
                        let idx: usize = layer.trim_start_matches('l').parse().unwrap_or(0);
                        vec![k.to_string(), format!("net.{}.{what}", 2 * idx)]
                    }
                };
                let src = find(&alias).ok_or_else(|| {
                    TactileError::Invalid(format!("no tensor named {} in the source", alias[0]))
                })?;
                let dst = vars
                    .get_mut(&key)
                    .ok_or_else(|| TactileError::Invalid(format!("variable {key} vanished")))?;
                if src.size() != dst.size() {
                    return Err(TactileError::Invalid(format!(
                        "{key}: source shape {:?}, expected {:?}",
                        src.size(),
                        dst.size()
                    )));
                }
                dst.f_copy_(&src.to_kind(Kind::Float))?;
            }
            Ok(())
        })
    }
}

/// A batch for `NormalModel::predict_into`: one output row per input row, at least one.
pub(crate) fn check_batch(
    electrodes: &[[f32; ELECTRODE_COUNT]],
    out: &[[f32; 3]],
) -> Result<(), TactileError> {
    if electrodes.len() != out.len() || electrodes.is_empty() {
        return Err(TactileError::Invalid(format!(
            "{} inputs for {} outputs",
            electrodes.len(),
            out.len()
        )));
    }
    Ok(())
}

impl NormalModel for ContactNormalNet {
    fn predict_into(
        &self,
        electrodes: &[[f32; ELECTRODE_COUNT]],
        out: &mut [[f32; 3]],
    ) -> Result<(), TactileError> {
        check_batch(electrodes, out)?;
        // the transform on the CPU, before libtorch: it checks every reading (a clear error for
        // an all-zero or non-finite one) and costs no tensor operations
        let features = self.transform.apply_rows(electrodes)?;
        let f = self.transform.features() as i64;
        let xs = Tensor::from_slice(&features).view([electrodes.len() as i64, f]);
        let y = tch::no_grad(|| self.combine(unit_rows(&self.forward_features(&xs))));
        output_into(&y, out)
    }
}
