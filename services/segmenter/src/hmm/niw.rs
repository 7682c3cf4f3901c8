//! Normal-inverse-Wishart posterior sampling of one state's Gaussian emission.
//!
//! Conjugate update (e.g. Gelman et al., *Bayesian Data Analysis*, §3.6) from the sufficient
//! statistics n, Σy, Σyyᵀ: κₙ = κ₀ + n, νₙ = ν₀ + n, μₙ = (κ₀μ₀ + Σy)/κₙ,
//! Ψₙ = Ψ₀ + Σyyᵀ + κ₀μ₀μ₀ᵀ − κₙμₙμₙᵀ. Then Σ ~ IW(Ψₙ, νₙ), μ ~ N(μₙ, Σ/κₙ).
//!
//! The sample is produced directly as a lower-triangular *precision factor* R with
//! Σ⁻¹ = RᵀR, which is what the likelihood kernel needs: with Ψₙ = LLᵀ and an upper
//! Bartlett factor B (B_ii² ~ χ²(νₙ − d + 1 + i), B_ij ~ N(0, 1) for j > i, 0-based),
//! W = L⁻ᵀBBᵀL⁻¹ ~ Wishart(Ψₙ⁻¹, νₙ), so Σ = W⁻¹ ~ IW(Ψₙ, νₙ) and R = BᵀL⁻¹.
//! No d × d inverse of a full matrix and no second Cholesky are needed.

use rand::Rng;
use rand_distr::{Distribution, Gamma, StandardNormal};

use super::linalg;
use super::settings::NiwPrior;
use crate::error::{Result, SegmenterError};

/// Scratch buffers of one posterior draw (allocated once per sampler).
#[derive(Debug, Clone)]
pub(crate) struct NiwScratch {
    psi: Vec<f64>,
    linv: Vec<f64>,
    bartlett: Vec<f64>,
    mu_n: Vec<f64>,
}

impl NiwScratch {
    pub(crate) fn new(d: usize) -> Self {
        Self {
            psi: vec![0.0; d * d],
            linv: vec![0.0; d * d],
            bartlett: vec![0.0; d * d],
            mu_n: vec![0.0; d],
        }
    }
}

/// ln(2π)/2.
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// Draws (μ, R) from the NIW posterior given n, `sum` = Σy and `sum_sq_upper` = Σyyᵀ (only its
/// upper triangle is read). Writes μ into `mean`, the lower-triangular precision factor into `r`, and
/// returns the Gaussian's log-normaliser −(d/2)ln 2π + Σ ln R_ii and ln|Ψₙ|.
#[allow(clippy::too_many_arguments)]
pub(crate) fn sample_posterior<R: Rng + ?Sized>(
    prior: &NiwPrior,
    n: f64,
    sum: &[f64],
    sum_sq_upper: &[f64],
    rng: &mut R,
    s: &mut NiwScratch,
    mean: &mut [f64],
    r: &mut [f64],
) -> Result<(f64, f64)> {
    let d = prior.dim();
    let kappa_n = prior.kappa0 + n;
    let nu_n = prior.nu0 + n;
    for i in 0..d {
        s.mu_n[i] = (prior.kappa0 * prior.mean[i] + sum[i]) / kappa_n;
    }
    for i in 0..d {
        for j in 0..=i {
            let sq = sum_sq_upper[j * d + i]; // upper triangle: row j ≤ column i
            let v = prior.scale[i * d + j] + sq + prior.kappa0 * prior.mean[i] * prior.mean[j]
                - kappa_n * s.mu_n[i] * s.mu_n[j];
            s.psi[i * d + j] = v;
            s.psi[j * d + i] = v;
        }
    }
    let (log_const, log_det_psi) =
        inverse_wishart_precision_factor(&mut s.psi, nu_n, d, rng, &mut s.linv, &mut s.bartlett, r)
            .map_err(|e| match e {
                SegmenterError::Numerical(m) => {
                    SegmenterError::Numerical(format!("NIW posterior scale {m} (n = {n})"))
                }
                e => e,
            })?;
    for m in mean.iter_mut() {
        *m = StandardNormal.sample(rng);
    }
    linalg::solve_lower_in_place(r, mean, d);
    let scale = 1.0 / kappa_n.sqrt();
    for i in 0..d {
        mean[i] = s.mu_n[i] + scale * mean[i];
    }
    Ok((log_const, log_det_psi))
}

/// Draws Σ ~ IW(Ψ, ν) as its lower-triangular precision factor R (Σ⁻¹ = RᵀR) by the Bartlett
/// construction of the module documentation. `psi` (d × d, lower triangle read) is overwritten
/// by its Cholesky factor; `linv` and `bartlett` are d × d scratch. Returns the Gaussian
/// log-normaliser −(d/2) ln 2π + Σ ln R_ii and ln|Ψ|.
pub(crate) fn inverse_wishart_precision_factor<R: Rng + ?Sized>(
    psi: &mut [f64],
    nu: f64,
    d: usize,
    rng: &mut R,
    linv: &mut [f64],
    bartlett: &mut [f64],
    r: &mut [f64],
) -> Result<(f64, f64)> {
    linalg::cholesky_in_place(psi, d).map_err(|p| {
        SegmenterError::Numerical(format!("lost positive definiteness at pivot {p}"))
    })?;
    let log_det_psi: f64 = (0..d).map(|i| 2.0 * psi[i * d + i].ln()).sum();
    linalg::invert_lower(psi, linv, d);
    bartlett.iter_mut().for_each(|v| *v = 0.0);
    for i in 0..d {
        let dof = nu - d as f64 + 1.0 + i as f64;
        let chi2 = Gamma::new(0.5 * dof, 2.0)
            .map_err(|e| SegmenterError::Numerical(format!("chi-square({dof}): {e}")))?
            .sample(rng);
        bartlett[i * d + i] = chi2.sqrt().max(f64::MIN_POSITIVE);
        for j in i + 1..d {
            bartlett[i * d + j] = StandardNormal.sample(rng);
        }
    }
    linalg::upper_transpose_times_lower(bartlett, linv, r, d);
    let mut log_const = -(d as f64) * HALF_LN_2PI;
    for i in 0..d {
        log_const += r[i * d + i].ln();
    }
    Ok((log_const, log_det_psi))
}

/// ln p(y₁…yₙ) under the NIW prior with (μ, Σ) integrated out, given ln|Ψₙ| of the posterior:
/// −(nd/2) ln π + ln Γ_d(νₙ/2) − ln Γ_d(ν₀/2) + (ν₀/2) ln|Ψ₀| − (νₙ/2) ln|Ψₙ| + (d/2) ln(κ₀/κₙ)
/// (e.g. Murphy, "Conjugate Bayesian analysis of the Gaussian distribution", 2007, §8).
pub(crate) fn log_marginal(prior: &NiwPrior, log_det_psi0: f64, n: f64, log_det_psi_n: f64) -> f64 {
    use super::special::ln_multivariate_gamma as lmg;
    let d = prior.dim();
    let df = d as f64;
    let (kn, nn) = (prior.kappa0 + n, prior.nu0 + n);
    -0.5 * n * df * std::f64::consts::PI.ln() + lmg(d, 0.5 * nn) - lmg(d, 0.5 * prior.nu0)
        + 0.5 * prior.nu0 * log_det_psi0
        - 0.5 * nn * log_det_psi_n
        + 0.5 * df * (prior.kappa0 / kn).ln()
}

/// One Gaussian drawn from an NIW posterior, in plain form.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianSample {
    /// μ.
    pub mean: Vec<f64>,
    /// Σ, row-major.
    pub covariance: Vec<f64>,
}

/// Draws one Gaussian from the NIW posterior of `prior` given row-major observations `data`
/// (`n × d`). Allocating convenience over the sampler's internal routine; validates inputs.
pub fn sample_niw_posterior<R: Rng + ?Sized>(
    prior: &NiwPrior,
    data: &[f64],
    rng: &mut R,
) -> Result<GaussianSample> {
    let d = prior.dim();
    prior.validate(d)?;
    if d == 0 || !data.len().is_multiple_of(d) || data.iter().any(|v| !v.is_finite()) {
        return Err(SegmenterError::InvalidObservations(
            "data must be finite, row-major n × d".into(),
        ));
    }
    let mut sum = vec![0.0; d];
    let mut sq = vec![0.0; d * d];
    for y in data.chunks_exact(d) {
        for i in 0..d {
            sum[i] += y[i];
            for j in i..d {
                sq[i * d + j] += y[i] * y[j];
            }
        }
    }
    let mut scratch = NiwScratch::new(d);
    let mut mean = vec![0.0; d];
    let mut r = vec![0.0; d * d];
    let n = (data.len() / d) as f64;
    sample_posterior(prior, n, &sum, &sq, rng, &mut scratch, &mut mean, &mut r)?;
    // Σ = R⁻¹R⁻ᵀ: Σ_ij = Σ_k (R⁻¹)_ik (R⁻¹)_jk over k ≤ min(i, j).
    let mut rinv = vec![0.0; d * d];
    linalg::invert_lower(&r, &mut rinv, d);
    let mut covariance = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..d {
            let mut s = 0.0;
            for k in 0..=i.min(j) {
                s += rinv[i * d + k] * rinv[j * d + k];
            }
            covariance[i * d + j] = s;
        }
    }
    Ok(GaussianSample { mean, covariance })
}
