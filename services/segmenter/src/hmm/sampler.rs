//! The blocked Gibbs sampler of the weak-limit sticky HDP-HMM with Gaussian (NIW) emissions
//! over several sequences sharing one model (Fox et al. 2011, appendix, Algorithm 3), or with
//! switching VAR(r) emissions under an MNIW prior (the sticky HDP-AR-HMM, Fox et al.; see
//! [`super::mniw`] and [`EmissionModel`]): the same sweep, with the stacked lags as extra
//! regressors in the likelihood kernel and the statistics, the first r steps of each
//! sequence conditioned on (emission likelihood 1 for every state, no statistics).
//!
//! Lifecycle: [`StickyHdpHmm::new`] allocates every buffer once for the data and settings;
//! [`StickyHdpHmm::start`] (re)starts a chain from a seed, drawing β, π and θ from their
//! priors; each [`StickyHdpHmm::step`] is one sweep:
//! 1. log-likelihoods of all L states at all steps (Cholesky precision factors, computed once
//!    per state per sweep; L × T × d(d+3)/2 work, plus L × T × d·r·d for VAR(r)),
//! 2. per sequence, scaled backward messages and forward sampling of z (blocked),
//! 3. transition counts n_jk and emission sufficient statistics,
//! 4. table counts m_jk, overrides w_j, concentrations, β, π_j, π₀,
//! 5. every state's (μ_k, Σ_k) from its NIW posterior (VAR(r): (A_k, Σ_k) from its MNIW
//!    posterior).
//!
//! No step allocates. Given the same data, settings and seed the chain is bit-for-bit
//! reproducible (see [`crate::Isa`] for why the vector paths do not change bits).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::kernel::{self, Isa, STEP_BLOCK, SequenceLikelihoods, StateGaussians};
use super::mniw::{self, MniwPrior, MniwScratch};
use super::niw::{self, NiwScratch};
use super::observations::Observations;
use super::settings::{EmissionModel, EmissionPrior, NiwPrior, SamplerSettings};
use super::sticky::Transitions;
use crate::error::{Result, SegmenterError, invalid};

/// Most values (samples × dim, all sequences together) one sampler takes: 4 Mi, 32 MiB of f64.
pub const MAX_SAMPLES_X_DIM: usize = 4 << 20;
/// Most memory one sampler (one trial's chain) may allocate, by [`memory_estimate`]: 1 GiB.
pub const MAX_SAMPLER_BYTES: u64 = 1 << 30;

/// Bytes a [`StickyHdpHmm`] with Gaussian emissions allocates for `samples` steps (all
/// sequences) of dimension `dim` with `truncation` states: the data twice (d·T),
/// log-likelihoods and likelihoods (T·L each), emission parameters and sufficient statistics
/// (L·d² twice, L·d thrice), transitions (≈ 4·L²), labels and scratch. Computed in u128 and
/// saturated, so absurd sizes cannot overflow it. [`memory_estimate_for`] covers every
/// emission model.
pub fn memory_estimate(samples: usize, dim: usize, truncation: usize) -> u64 {
    memory_estimate_for(samples, dim, truncation, EmissionModel::Gaussian)
}

/// [`memory_estimate`] for any emission model: VAR(r) stores the data with its r lags
/// (p = d(r + 1) values per step, twice), statistics of x_t = \[y_t; ȳ_t\] (L·p², L·p), the
/// coefficients (L·d·r·d) and one more label per step.
pub fn memory_estimate_for(
    samples: usize,
    dim: usize,
    truncation: usize,
    emission: EmissionModel,
) -> u64 {
    let (t, d, l) = (samples as u128, dim as u128, truncation as u128);
    let r = emission.order() as u128;
    let m = |a: u128, b: u128| a.saturating_mul(b);
    let (lags, p) = (m(r, d), m(r.saturating_add(1), d));
    let block = STEP_BLOCK as u128;
    let tp = t.div_ceil(block).saturating_mul(block);
    let words = [
        m(m(2, p), tp),
        m(m(2, tp), l),
        tp,
        t,
        if r > 0 { t } else { 0 },
        m(m(l, d), d),
        m(m(l, p), p),
        m(m(2, l), d),
        m(l, p),
        m(m(l, d), lags),
        m(m(4, l), l),
        m(8, l),
        m(m(4, d), d),
        m(lags, lags),
        m(m(2, d), lags),
    ]
    .into_iter()
    .fold(0u128, u128::saturating_add);
    u64::try_from(words.saturating_mul(8)).unwrap_or(u64::MAX)
}

/// Refuses, before anything is allocated, data of more than [`MAX_SAMPLES_X_DIM`] values or a
/// sampler needing more than [`MAX_SAMPLER_BYTES`] ([`memory_estimate`]). Returns the estimate.
/// Gaussian emissions; [`check_size_for`] covers every emission model.
pub fn check_size(samples: usize, dim: usize, truncation: usize) -> Result<u64> {
    check_size_for(samples, dim, truncation, EmissionModel::Gaussian)
}

/// [`check_size`] for any emission model ([`memory_estimate_for`]).
pub fn check_size_for(
    samples: usize,
    dim: usize,
    truncation: usize,
    emission: EmissionModel,
) -> Result<u64> {
    let values = samples.saturating_mul(dim);
    if values > MAX_SAMPLES_X_DIM {
        return Err(SegmenterError::TooLarge(format!(
            "{samples} samples × dim {dim} = {values} values, at most {MAX_SAMPLES_X_DIM}"
        )));
    }
    let bytes = memory_estimate_for(samples, dim, truncation, emission);
    if bytes > MAX_SAMPLER_BYTES {
        return Err(SegmenterError::TooLarge(format!(
            "{samples} samples, dim {dim}, truncation {truncation}: the sampler would need ≈ {} MiB, at most {} MiB",
            bytes >> 20,
            MAX_SAMPLER_BYTES >> 20
        )));
    }
    Ok(bytes)
}

/// The random-number generator of a chain.
pub type ChainRng = ChaCha8Rng;

/// The generator of trial `trial` of a job seeded `job_seed`: ChaCha8 keyed by the job seed,
/// stream = trial index, so every trial has its own independent stream and can be recreated
/// anywhere from (job seed, trial index) alone.
pub fn trial_rng(job_seed: u64, trial: u32) -> ChainRng {
    let mut rng = ChaCha8Rng::seed_from_u64(job_seed);
    rng.set_stream(u64::from(trial));
    rng
}

/// What one sweep measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepStats {
    /// Sweeps done since `start` (1 after the first).
    pub iteration: usize,
    /// The sample's joint log-likelihood ln p(y, z | β, α, κ): emission parameters and
    /// transition rows integrated out by conjugacy (NIW marginal per state, Dirichlet-
    /// multinomial per row). Its Bayesian Occam factor penalises states the data do not need;
    /// this is the criterion for the best sample and the best trial.
    pub joint_log_likelihood: f64,
    /// ln p(y, z | π, θ) of the sampled z under the parameters it was sampled with (always
    /// grows with more, tighter states; reported, not used for selection).
    pub conditional_log_likelihood: f64,
    /// ln p(y | π, θ) (forward–backward marginal) under the same parameters.
    pub marginal_log_likelihood: f64,
    /// Distinct states in the sampled z.
    pub states_used: usize,
    /// α (the DP concentration of the transitions) after the sweep.
    pub alpha: f64,
    /// γ (the top-level DP concentration), likewise.
    pub gamma: f64,
    /// κ (the self-transition stickiness), likewise.
    pub kappa: f64,
}

/// One chain of the sticky HDP-HMM blocked Gibbs sampler.
pub struct StickyHdpHmm {
    isa: Isa,
    d: usize,
    l: usize,
    settings: SamplerSettings,
    /// NIW prior in the centred coordinates the sampler works in, and ln|Ψ₀|.
    prior: NiwPrior,
    log_det_psi0: f64,
    /// Autoregressive emissions: r (0 for Gaussian), m = r·d lag values per step, the width
    /// p = d + m of a statistics row x_t = \[y_t; ȳ_t\], and the MNIW prior (S₀ = Ψ₀).
    order: usize,
    m: usize,
    p: usize,
    mniw_prior: MniwPrior,
    /// Start of each sequence in the concatenated timeline, plus the total at the end.
    offsets: Vec<usize>,
    tp: usize,
    /// (d + m) × tp, dimension-major: the observations, then their lags (zero before a
    /// sequence's start).
    y_dm: Vec<f64>,
    /// Rows x_t (p wide) of the steps that enter the statistics: every step for Gaussian
    /// emissions, all but the first r of each sequence for VAR(r).
    y_rm: Vec<f64>,
    /// The labels of those rows (VAR(r) only; Gaussian statistics read `z`).
    z_stats: Vec<usize>,
    means: Vec<f64>,
    r: Vec<f64>,
    b: Vec<f64>,
    /// −R_k A_k per state (L × d × m; VAR(r) only).
    neg_g: Vec<f64>,
    log_const: Vec<f64>,
    ll: Vec<f64>,
    lik: Vec<f64>,
    row_max: Vec<f64>,
    z: Vec<usize>,
    counts: Vec<f64>,
    sum: Vec<f64>,
    sum_sq: Vec<f64>,
    used: Vec<bool>,
    probs: Vec<f64>,
    msg: Vec<f64>,
    msg_new: Vec<f64>,
    trans: Transitions,
    niw: NiwScratch,
    mniw: MniwScratch,
    rng: ChainRng,
    iteration: usize,
}

impl StickyHdpHmm {
    /// Allocates a sampler for `data` (validated settings), using the best instruction set of
    /// this CPU.
    pub fn new(data: &Observations, settings: &SamplerSettings) -> Result<Self> {
        Self::with_isa(data, settings, Isa::detect())
    }

    /// As [`StickyHdpHmm::new`] on a chosen instruction set (must be supported).
    pub fn with_isa(data: &Observations, settings: &SamplerSettings, isa: Isa) -> Result<Self> {
        let d = data.dim();
        settings.validate(d)?;
        check_size_for(data.total_len(), d, settings.truncation, settings.emission)?;
        if !isa.supported() {
            return Err(invalid(
                "isa",
                format!("{isa:?} is not supported by this CPU"),
            ));
        }
        let l = settings.truncation;
        let (mean, var) = data.mean_and_variance();
        let prior = match &settings.emission_prior {
            EmissionPrior::Explicit(p) => {
                let mut p = p.clone();
                for (m, c) in p.mean.iter_mut().zip(&mean) {
                    *m -= c;
                }
                p
            }
            EmissionPrior::FromData {
                kappa0,
                covariance_fraction,
                dof_extra,
            } => {
                let nu0 = d as f64 + 1.0 + dof_extra;
                let vmax = var.iter().cloned().fold(0.0, f64::max).max(1e-300);
                let mut p = NiwPrior::isotropic(d, *kappa0, nu0, 0.0);
                for i in 0..d {
                    p.scale[i * d + i] =
                        covariance_fraction * (nu0 - d as f64 - 1.0) * var[i].max(1e-12 * vmax);
                }
                p
            }
        };
        let mut chol = prior.scale.clone();
        super::linalg::cholesky_in_place(&mut chol, d)
            .map_err(|_| invalid("emission_prior.scale", "not positive definite"))?;
        let log_det_psi0 = (0..d).map(|i| 2.0 * chol[i * d + i].ln()).sum();
        let mut offsets = Vec::with_capacity(data.num_sequences() + 1);
        let mut total = 0;
        for s in 0..data.num_sequences() {
            offsets.push(total);
            total += data.len_of(s);
        }
        offsets.push(total);
        let tp = total.div_ceil(STEP_BLOCK) * STEP_BLOCK;
        let order = settings.emission.order();
        let (m, p) = (order * d, (order + 1) * d);
        let conditioned: usize = (0..data.num_sequences())
            .map(|s| data.len_of(s).min(order))
            .sum();
        let rows = total - conditioned;
        let mut y_dm = vec![0.0; p * tp];
        let mut y_rm = vec![0.0; p * rows];
        let mut t = 0;
        let mut row = 0;
        for seq in data.sequences() {
            for u in 0..seq.len() / d {
                // Lag j of step u (j = 0: the observation itself).
                for j in 0..=order.min(u) {
                    for i in 0..d {
                        y_dm[(j * d + i) * tp + t] = seq[(u - j) * d + i] - mean[i];
                    }
                }
                if u >= order {
                    for j in 0..=order {
                        for i in 0..d {
                            y_rm[row * p + j * d + i] = seq[(u - j) * d + i] - mean[i];
                        }
                    }
                    row += 1;
                }
                t += 1;
            }
        }
        let trans = Transitions::new(l);
        Ok(Self {
            isa,
            d,
            l,
            settings: settings.clone(),
            mniw_prior: MniwPrior::from_niw(&prior),
            prior,
            log_det_psi0,
            order,
            m,
            p,
            offsets,
            tp,
            y_dm,
            y_rm,
            z_stats: vec![0; if order > 0 { rows } else { 0 }],
            means: vec![0.0; l * d],
            r: vec![0.0; l * d * d],
            b: vec![0.0; l * d],
            neg_g: vec![0.0; l * d * m],
            log_const: vec![0.0; l],
            ll: vec![0.0; tp * l],
            lik: vec![0.0; tp * l],
            row_max: vec![0.0; tp],
            z: vec![0; total],
            counts: vec![0.0; l],
            sum: vec![0.0; l * p],
            sum_sq: vec![0.0; l * p * p],
            used: vec![false; l],
            probs: vec![0.0; l],
            msg: vec![0.0; trans.lp],
            msg_new: vec![0.0; trans.lp],
            trans,
            niw: NiwScratch::new(d),
            mniw: MniwScratch::new(d, m),
            rng: trial_rng(0, 0),
            iteration: 0,
        })
    }

    /// Restarts the chain with generator `rng`: α, γ, κ from the settings; β, π, π₀ and every
    /// state's emission drawn from their priors. The first `step` then samples z from them.
    pub fn start(&mut self, rng: ChainRng) -> Result<()> {
        self.rng = rng;
        self.iteration = 0;
        self.z.iter_mut().for_each(|v| *v = 0);
        self.counts.iter_mut().for_each(|v| *v = 0.0);
        self.sum.iter_mut().for_each(|v| *v = 0.0);
        self.sum_sq.iter_mut().for_each(|v| *v = 0.0);
        self.trans
            .init(&self.settings.concentrations, &mut self.rng)?;
        self.sample_emissions().map(|_| ())
    }

    /// One blocked Gibbs sweep (see the module documentation).
    pub fn step(&mut self) -> Result<SweepStats> {
        let (l, d) = (self.l, self.d);
        {
            let g = StateGaussians {
                d,
                l,
                r: &self.r,
                b: &self.b,
                log_const: &self.log_const,
                lags: self.m,
                neg_g: &self.neg_g,
            };
            kernel::log_likelihoods(
                self.isa,
                &g,
                &self.y_dm,
                self.tp,
                &mut self.ll,
                &mut self.lik,
                &mut self.row_max,
            );
        }
        // VAR(r): the first r steps of a sequence are conditioned on (no lags): likelihood 1.
        for s in 0..self.offsets.len() - 1 {
            let (a, e) = (self.offsets[s], self.offsets[s + 1]);
            for t in a..e.min(a + self.order) {
                self.ll[t * l..(t + 1) * l]
                    .iter_mut()
                    .for_each(|v| *v = 0.0);
                self.lik[t * l..(t + 1) * l]
                    .iter_mut()
                    .for_each(|v| *v = 1.0);
                self.row_max[t] = 0.0;
            }
        }
        let mut joint = 0.0;
        let mut marginal = 0.0;
        for s in 0..self.offsets.len() - 1 {
            let (a, e) = (self.offsets[s], self.offsets[s + 1]);
            let log_norm = kernel::backward_messages(
                self.isa,
                l,
                &self.trans.pi_t,
                SequenceLikelihoods {
                    ll: &self.ll[a * l..e * l],
                    row_max: &self.row_max[a..e],
                    lik: &mut self.lik[a * l..e * l],
                },
                &mut self.msg,
                &mut self.msg_new,
            );
            let mut prev = usize::MAX;
            for t in a..e {
                let w = &self.lik[t * l..(t + 1) * l];
                let row = if prev == usize::MAX {
                    &self.trans.pi0[..]
                } else {
                    &self.trans.pi[prev * l..(prev + 1) * l]
                };
                let mut total = 0.0;
                for k in 0..l {
                    self.probs[k] = row[k] * w[k];
                    total += self.probs[k];
                }
                if total.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    // Every path underflowed through π (only possible at probabilities below
                    // ~1e-300): fall back to the emission/message weights alone.
                    total = 0.0;
                    for k in 0..l {
                        self.probs[k] = w[k];
                        total += w[k];
                    }
                }
                if prev == usize::MAX {
                    marginal += log_norm + total.ln();
                }
                let u = self.rng.random::<f64>() * total;
                let mut acc = 0.0;
                let mut k_new = l - 1;
                for k in 0..l {
                    acc += self.probs[k];
                    if u < acc {
                        k_new = k;
                        break;
                    }
                }
                while self.probs[k_new] == 0.0 && k_new > 0 {
                    k_new -= 1;
                }
                joint += if prev == usize::MAX {
                    self.trans.log_pi0[k_new]
                } else {
                    self.trans.log_pi[prev * l + k_new]
                } + self.ll[t * l + k_new];
                self.z[t] = k_new;
                prev = k_new;
            }
        }
        let offsets = &self.offsets;
        let z = &self.z;
        self.trans
            .count((0..offsets.len() - 1).map(|s| &z[offsets[s]..offsets[s + 1]]));
        let labels = if self.order == 0 {
            &self.z[..]
        } else {
            let mut row = 0;
            for s in 0..self.offsets.len() - 1 {
                let (a, e) = (self.offsets[s], self.offsets[s + 1]);
                for t in (a + self.order).min(e)..e {
                    self.z_stats[row] = self.z[t];
                    row += 1;
                }
            }
            &self.z_stats[..]
        };
        kernel::sufficient_statistics(
            self.isa,
            self.p,
            labels,
            &self.y_rm,
            &mut self.counts,
            &mut self.sum,
            &mut self.sum_sq,
        );
        let log_p_z = self.trans.log_collapsed_sequence();
        self.trans.resample(
            self.settings.concentrations.resample.as_ref(),
            &mut self.rng,
        )?;
        let log_p_y_given_z = self.sample_emissions()?;
        self.iteration += 1;
        Ok(SweepStats {
            iteration: self.iteration,
            joint_log_likelihood: log_p_z + log_p_y_given_z,
            conditional_log_likelihood: joint,
            marginal_log_likelihood: marginal,
            states_used: self.states_used(),
            alpha: self.trans.alpha,
            gamma: self.trans.gamma,
            kappa: self.trans.kappa,
        })
    }

    /// Draws every state's emission from its NIW (VAR(r): MNIW) posterior; returns ln p(y | z)
    /// with the emission parameters integrated out.
    fn sample_emissions(&mut self) -> Result<f64> {
        let d = self.d;
        let mut log_marginal = 0.0;
        if self.order > 0 {
            let (m, p) = (self.m, self.p);
            for k in 0..self.l {
                let draw = mniw::sample_posterior(
                    &self.mniw_prior,
                    d,
                    m,
                    self.counts[k],
                    &self.sum_sq[k * p * p..(k + 1) * p * p],
                    &mut self.rng,
                    &mut self.mniw,
                    &mut self.r[k * d * d..(k + 1) * d * d],
                    &mut self.neg_g[k * d * m..(k + 1) * d * m],
                )?;
                self.log_const[k] = draw.log_const;
                if self.counts[k] > 0.0 {
                    log_marginal += mniw::log_marginal(
                        &self.mniw_prior,
                        d,
                        m,
                        self.log_det_psi0,
                        self.counts[k],
                        &draw,
                    );
                }
            }
            return Ok(log_marginal);
        }
        for k in 0..self.l {
            let mean = &mut self.means[k * d..(k + 1) * d];
            let r = &mut self.r[k * d * d..(k + 1) * d * d];
            let (log_const, log_det_psi_n) = niw::sample_posterior(
                &self.prior,
                self.counts[k],
                &self.sum[k * d..(k + 1) * d],
                &self.sum_sq[k * d * d..(k + 1) * d * d],
                &mut self.rng,
                &mut self.niw,
                mean,
                r,
            )?;
            self.log_const[k] = log_const;
            if self.counts[k] > 0.0 {
                log_marginal += niw::log_marginal(
                    &self.prior,
                    self.log_det_psi0,
                    self.counts[k],
                    log_det_psi_n,
                );
            }
            super::linalg::lower_times_vector(r, mean, &mut self.b[k * d..(k + 1) * d], d);
        }
        Ok(log_marginal)
    }

    fn states_used(&mut self) -> usize {
        self.used.iter_mut().for_each(|u| *u = false);
        for &k in &self.z {
            self.used[k] = true;
        }
        self.used.iter().filter(|&&u| u).count()
    }

    /// The current state sequence over the concatenated timeline.
    pub fn states(&self) -> &[usize] {
        &self.z
    }

    /// Start of each sequence in [`StickyHdpHmm::states`], plus the total length at the end.
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }

    /// The emission model.
    pub fn emission(&self) -> EmissionModel {
        self.settings.emission
    }

    /// Truncation level L.
    pub fn truncation(&self) -> usize {
        self.l
    }

    /// The instruction set in use.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Sweeps since `start`.
    pub fn iteration(&self) -> usize {
        self.iteration
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn sizes_are_checked_before_allocating() {
        // A paper-sized job: 20 demonstrations of 2000 steps, ψ of dim 12, L = 20.
        let ok = check_size(40_000, 12, 20).expect("fits");
        assert!(ok < 64 << 20, "{ok} bytes");
        // samples × dim over the cap.
        let e = check_size(1 << 20, 8, 10).unwrap_err().to_string();
        assert!(e.contains("at most 4194304"), "{e}");
        // Within samples × dim, but T·L log-likelihoods beyond 1 GiB.
        let e = check_size(400_000, 2, 1000).unwrap_err().to_string();
        assert!(e.contains("MiB, at most 1024 MiB"), "{e}");
        // L·d² (a huge dim) beyond 1 GiB with few samples.
        assert!(check_size(2, 2_000_000, 1000).is_err());
        // Absurd numbers saturate, never overflow.
        assert_eq!(
            memory_estimate(usize::MAX, usize::MAX, usize::MAX),
            u64::MAX
        );
        assert!(check_size(usize::MAX, usize::MAX, 1).is_err());
    }

    use super::*;
    use crate::hmm::known_hmm::GaussianHmm;
    use crate::hmm::settings::Concentrations;

    fn small(seed: u64) -> (Observations, SamplerSettings) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let hmm = GaussianHmm::random(3, 3, 2.0, 0.9, &mut rng);
        let seqs = (0..2).map(|_| hmm.sample(70, &mut rng).0).collect();
        let obs = Observations::new(3, seqs).unwrap();
        let settings = SamplerSettings {
            truncation: 5,
            iterations: 10,
            burn_in: 0,
            concentrations: Concentrations {
                alpha: 2.0,
                gamma: 2.0,
                kappa: 5.0,
                resample: None,
            },
            emission_prior: EmissionPrior::default(),
            emission: EmissionModel::Gaussian,
        };
        (obs, settings)
    }

    /// ln N(y; μ, Σ) straight from μ and Σ = (RᵀR)⁻¹ (Cholesky of Σ, not the kernel's path).
    fn gaussian_log_pdf(y: &[f64], mean: &[f64], r: &[f64], d: usize) -> f64 {
        let mut rinv = vec![0.0; d * d];
        super::super::linalg::invert_lower(r, &mut rinv, d);
        let mut sigma = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..d {
                sigma[i * d + j] = (0..=i.min(j))
                    .map(|k| rinv[i * d + k] * rinv[j * d + k])
                    .sum();
            }
        }
        let mut c = sigma.clone();
        super::super::linalg::cholesky_in_place(&mut c, d).unwrap();
        let mut e: Vec<f64> = y.iter().zip(mean).map(|(a, b)| a - b).collect();
        super::super::linalg::solve_lower_in_place(&c, &mut e, d);
        let quad: f64 = e.iter().map(|v| v * v).sum();
        let logdet: f64 = (0..d).map(|i| 2.0 * c[i * d + i].ln()).sum();
        -0.5 * (d as f64 * (2.0 * std::f64::consts::PI).ln() + logdet + quad)
    }

    #[test]
    fn marginal_likelihood_matches_a_direct_forward_pass() {
        for isa in [Isa::Portable, Isa::detect()] {
            let (obs, settings) = small(3);
            let mut s = StickyHdpHmm::with_isa(&obs, &settings, isa).unwrap();
            s.start(trial_rng(9, 1)).unwrap();
            s.step().unwrap();
            // Snapshot parameters, then compute ln p(y | π, θ) by a plain log-domain forward
            // recursion and compare with what the next sweep reports.
            let (l, d) = (s.l, s.d);
            let pi = s.trans.pi.clone();
            let pi0 = s.trans.pi0.clone();
            let mut expected = 0.0;
            for q in 0..s.offsets.len() - 1 {
                let (a, e) = (s.offsets[q], s.offsets[q + 1]);
                let lp = |t: usize, k: usize| {
                    gaussian_log_pdf(
                        &s.y_rm[t * d..(t + 1) * d],
                        &s.means[k * d..(k + 1) * d],
                        &s.r[k * d * d..(k + 1) * d * d],
                        d,
                    )
                };
                let mut alpha: Vec<f64> = (0..l).map(|k| pi0[k].ln() + lp(a, k)).collect();
                for t in a + 1..e {
                    alpha = (0..l)
                        .map(|k| {
                            let terms: Vec<f64> =
                                (0..l).map(|j| alpha[j] + pi[j * l + k].ln()).collect();
                            let m = terms.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                            m + terms.iter().map(|v| (v - m).exp()).sum::<f64>().ln() + lp(t, k)
                        })
                        .collect();
                }
                let m = alpha.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                expected += m + alpha.iter().map(|v| (v - m).exp()).sum::<f64>().ln();
            }
            let got = s.step().unwrap().marginal_log_likelihood;
            assert!(
                (got - expected).abs() < 1e-8 * expected.abs(),
                "{isa:?}: {got} vs {expected}"
            );
        }
    }

    /// Kernel log-likelihoods of VAR(r) emissions against ln N(y_t − Σ_j A_j y_{t−j}; 0, Σ)
    /// computed from A = R⁻¹G and R directly, and the marginal against a plain forward pass.
    #[test]
    fn autoregressive_marginal_matches_a_direct_forward_pass() {
        for order in [1, 2] {
            for isa in [Isa::Portable, Isa::detect()] {
                let (obs, mut settings) = small(5);
                settings.emission = EmissionModel::Autoregressive { order };
                let mut s = StickyHdpHmm::with_isa(&obs, &settings, isa).unwrap();
                s.start(trial_rng(2, 3)).unwrap();
                s.step().unwrap();
                let (l, d, m) = (s.l, s.d, s.m);
                // A_k = R_k⁻¹ G_k, column by column.
                let mut a = vec![0.0; l * d * m];
                for k in 0..l {
                    for c in 0..m {
                        let mut col: Vec<f64> =
                            (0..d).map(|i| -s.neg_g[(k * d + i) * m + c]).collect();
                        super::super::linalg::solve_lower_in_place(
                            &s.r[k * d * d..(k + 1) * d * d],
                            &mut col,
                            d,
                        );
                        for i in 0..d {
                            a[(k * d + i) * m + c] = col[i];
                        }
                    }
                }
                // Centred observations, row-major, straight from the input.
                let (mean, _) = obs.mean_and_variance();
                let y: Vec<f64> = obs
                    .sequences()
                    .iter()
                    .flat_map(|q| {
                        q.chunks_exact(d)
                            .flat_map(|r| r.iter().zip(&mean).map(|(v, c)| v - c))
                    })
                    .collect();
                let pi = s.trans.pi.clone();
                let pi0 = s.trans.pi0.clone();
                let mut expected = 0.0;
                for q in 0..s.offsets.len() - 1 {
                    let (start, end) = (s.offsets[q], s.offsets[q + 1]);
                    let lp = |t: usize, k: usize| {
                        if t < start + order {
                            return 0.0;
                        }
                        let e: Vec<f64> = (0..d)
                            .map(|i| {
                                let mut v = y[t * d + i];
                                for lag in 1..=order {
                                    for j in 0..d {
                                        v -= a[(k * d + i) * m + (lag - 1) * d + j]
                                            * y[(t - lag) * d + j];
                                    }
                                }
                                v
                            })
                            .collect();
                        gaussian_log_pdf(&e, &vec![0.0; d], &s.r[k * d * d..(k + 1) * d * d], d)
                    };
                    let mut alpha: Vec<f64> = (0..l).map(|k| pi0[k].ln() + lp(start, k)).collect();
                    for t in start + 1..end {
                        alpha = (0..l)
                            .map(|k| {
                                let terms: Vec<f64> =
                                    (0..l).map(|j| alpha[j] + pi[j * l + k].ln()).collect();
                                let mx = terms.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                                mx + terms.iter().map(|v| (v - mx).exp()).sum::<f64>().ln()
                                    + lp(t, k)
                            })
                            .collect();
                    }
                    let mx = alpha.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                    expected += mx + alpha.iter().map(|v| (v - mx).exp()).sum::<f64>().ln();
                }
                let got = s.step().unwrap().marginal_log_likelihood;
                assert!(
                    (got - expected).abs() < 1e-8 * expected.abs(),
                    "r = {order}, {isa:?}: {got} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn every_instruction_set_gives_the_same_chain() {
        for emission in [
            EmissionModel::Gaussian,
            EmissionModel::Autoregressive { order: 2 },
        ] {
            let (obs, mut settings) = small(4);
            settings.emission = emission;
            let mut runs = Vec::new();
            for isa in [Isa::Portable, Isa::Avx2Fma, Isa::Avx512] {
                if !isa.supported() {
                    continue;
                }
                let mut s = StickyHdpHmm::with_isa(&obs, &settings, isa).unwrap();
                s.start(trial_rng(5, 2)).unwrap();
                let mut lls = Vec::new();
                for _ in 0..8 {
                    lls.push(s.step().unwrap().joint_log_likelihood.to_bits());
                }
                runs.push((lls, s.states().to_vec()));
            }
            for r in &runs[1..] {
                assert_eq!(r, &runs[0], "{emission}");
            }
        }
    }
}
