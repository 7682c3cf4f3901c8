//! Matrix-normal inverse-Wishart (MNIW) posterior of one state's switching-VAR(r) emission,
//! the emission model of the sticky HDP-AR-HMM (Fox et al., "Nonparametric Bayesian learning of
//! switching linear dynamical systems", NIPS 2009, and the sticky HDP-HMM paper's AR variant,
//! Ann. Appl. Stat. 2011; conjugate update as in their appendix on the MNIW prior).
//!
//! Model of state k: y_t = A ȳ_t + e_t, e_t ~ N(0, Σ), with the stacked lags
//! ȳ_t = \[y_{t−1}; …; y_{t−r}\] ∈ ℝ^m, m = r·d, and A = \[A_1 … A_r\] (d × m).
//!
//! Prior: Σ ~ IW(S₀, ν₀), A | Σ ~ MN(M₀ = 0, Σ, K₀⁻¹) with K₀ = κ₀ I_m, i.e.
//! vec(A) ~ N(0, K₀⁻¹ ⊗ Σ).
//!
//! Posterior from the statistics of the steps assigned to k:
//! S_ȳȳ = Σ ȳ_t ȳ_tᵀ, S_yȳ = Σ y_t ȳ_tᵀ, S_yy = Σ y_t y_tᵀ, n steps:
//! K_n = S_ȳȳ + K₀, M_n = S_yȳ K_n⁻¹, S_n = S₀ + S_yy − S_yȳ K_n⁻¹ S_yȳᵀ, ν_n = ν₀ + n;
//! Σ ~ IW(S_n, ν_n), then A | Σ ~ MN(M_n, Σ, K_n⁻¹).
//!
//! Computation: K_n = L_K L_Kᵀ (Cholesky); V = S_yȳ L_K⁻ᵀ, so S_yȳ K_n⁻¹ S_yȳᵀ = V Vᵀ and
//! M_n = V L_K⁻¹. Σ is drawn as its precision factor R (Σ⁻¹ = RᵀR, Bartlett, as in
//! [`super::niw`]). With Z a d × m standard normal matrix, A = M_n + R⁻¹ Z L_K⁻¹ has
//! A | Σ ~ MN(M_n, Σ, K_n⁻¹) (rows R⁻¹, columns L_K⁻ᵀ). The likelihood kernel needs only
//! G = R A = R M_n + Z L_K⁻¹ — no solve with R — since
//! ln N(y_t; A ȳ_t, Σ) = −(d/2) ln 2π + Σ ln R_ii − ½‖R y_t − G ȳ_t‖².
//!
//! Marginal likelihood with (A, Σ) integrated out (used for the joint log-likelihood; the
//! matrix analogue of the NIW one, where (κ₀/κ_n)^{d/2} becomes (|K₀|/|K_n|)^{d/2}):
//! ln p(Y | Ȳ) = −(nd/2) ln π + ln Γ_d(ν_n/2) − ln Γ_d(ν₀/2) + (ν₀/2) ln|S₀| − (ν_n/2) ln|S_n|
//! + (d/2)(ln|K₀| − ln|K_n|).

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use super::linalg;
use super::niw::inverse_wishart_precision_factor;
use super::settings::{MAX_AR_ORDER, NiwPrior};
use crate::error::{Result, SegmenterError, invalid};

/// Matrix-normal inverse-Wishart prior of one state's VAR(r) emission:
/// Σ ~ IW(S₀, ν₀), A | Σ ~ MN(0, Σ, (κ₀ I)⁻¹).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MniwPrior {
    /// κ₀ > 0: precision scale of the coefficients (K₀ = κ₀ I); the prior standard deviation
    /// of an entry of A is about σ/√κ₀.
    pub kappa0: f64,
    /// ν₀ > d − 1: degrees of freedom of Σ.
    pub nu0: f64,
    /// S₀: d × d symmetric positive-definite scale of Σ, row-major.
    pub scale: Vec<f64>,
}

impl MniwPrior {
    /// The MNIW prior with the scale, degrees of freedom and κ₀ of an NIW prior (its mean is
    /// not used: the coefficients are centred at 0).
    pub fn from_niw(p: &NiwPrior) -> Self {
        Self {
            kappa0: p.kappa0,
            nu0: p.nu0,
            scale: p.scale.clone(),
        }
    }

    /// Dimension d.
    pub fn dim(&self) -> usize {
        (self.scale.len() as f64).sqrt().round() as usize
    }

    /// Checks κ₀ > 0, ν₀ > d − 1 and that S₀ is a symmetric positive-definite d × d matrix.
    pub fn validate(&self, dim: usize) -> Result<()> {
        let niw = NiwPrior {
            mean: vec![0.0; dim],
            kappa0: self.kappa0,
            nu0: self.nu0,
            scale: self.scale.clone(),
        };
        niw.validate(dim)
    }
}

/// Scratch buffers of one posterior draw (allocated once per sampler).
#[derive(Debug, Clone)]
pub(crate) struct MniwScratch {
    /// K_n, then its Cholesky factor L_K (m × m).
    kn: Vec<f64>,
    /// V = S_yȳ L_K⁻ᵀ, then M_n (d × m).
    v: Vec<f64>,
    /// S_n, then its Cholesky factor (d × d).
    s: Vec<f64>,
    linv: Vec<f64>,
    bartlett: Vec<f64>,
    /// One row of Z L_K⁻¹ (m).
    row: Vec<f64>,
}

impl MniwScratch {
    pub(crate) fn new(d: usize, m: usize) -> Self {
        Self {
            kn: vec![0.0; m * m],
            v: vec![0.0; d * m],
            s: vec![0.0; d * d],
            linv: vec![0.0; d * d],
            bartlett: vec![0.0; d * d],
            row: vec![0.0; m],
        }
    }
}

/// What one posterior draw returns besides (R, G).
#[derive(Debug, Clone, Copy)]
pub(crate) struct MniwDraw {
    /// −(d/2) ln 2π + Σ ln R_ii.
    pub log_const: f64,
    /// ln|S_n|.
    pub log_det_s: f64,
    /// ln|K_n|.
    pub log_det_k: f64,
}

/// Draws (Σ, A) from the MNIW posterior given n and the full statistics `s_xx` of the stacked
/// vectors x_t = \[y_t; ȳ_t\] (p × p row-major, p = d + m: S_yy top left, S_yȳ top right,
/// S_ȳȳ bottom right). Writes the lower-triangular precision factor R (d × d) into `r` and
/// −G = −R A (d × m) into `neg_g`, the kernel's form.
#[allow(clippy::too_many_arguments)]
pub(crate) fn sample_posterior<R: Rng + ?Sized>(
    prior: &MniwPrior,
    d: usize,
    m: usize,
    n: f64,
    s_xx: &[f64],
    rng: &mut R,
    w: &mut MniwScratch,
    r: &mut [f64],
    neg_g: &mut [f64],
) -> Result<MniwDraw> {
    let p = d + m;
    for a in 0..m {
        for b in 0..m {
            w.kn[a * m + b] = s_xx[(d + a) * p + d + b] + if a == b { prior.kappa0 } else { 0.0 };
        }
    }
    linalg::cholesky_in_place(&mut w.kn, m).map_err(|q| {
        SegmenterError::Numerical(format!(
            "MNIW posterior K_n lost positive definiteness at pivot {q} (n = {n})"
        ))
    })?;
    let log_det_k: f64 = (0..m).map(|a| 2.0 * w.kn[a * m + a].ln()).sum();
    // v_i = L_K⁻¹ (row i of S_yȳ)ᵀ.
    for i in 0..d {
        let v = &mut w.v[i * m..(i + 1) * m];
        v.copy_from_slice(&s_xx[i * p + d..i * p + p]);
        linalg::solve_lower_in_place(&w.kn, v, m);
    }
    for i in 0..d {
        for j in 0..=i {
            let vv: f64 = (0..m).map(|a| w.v[i * m + a] * w.v[j * m + a]).sum();
            let v = prior.scale[i * d + j] + s_xx[i * p + j] - vv;
            w.s[i * d + j] = v;
            w.s[j * d + i] = v;
        }
    }
    let (log_const, log_det_s) = inverse_wishart_precision_factor(
        &mut w.s,
        prior.nu0 + n,
        d,
        rng,
        &mut w.linv,
        &mut w.bartlett,
        r,
    )
    .map_err(|e| match e {
        SegmenterError::Numerical(msg) => {
            SegmenterError::Numerical(format!("MNIW posterior scale S_n {msg} (n = {n})"))
        }
        e => e,
    })?;
    // M_n row i = L_K⁻ᵀ v_i.
    for i in 0..d {
        linalg::solve_lower_transpose_in_place(&w.kn, &mut w.v[i * m..(i + 1) * m], m);
    }
    // G = R M_n + Z L_K⁻¹, row by row (row i of Z L_K⁻¹ solves x L_K = z_i).
    for i in 0..d {
        for x in w.row.iter_mut() {
            *x = StandardNormal.sample(rng);
        }
        linalg::solve_lower_transpose_in_place(&w.kn, &mut w.row, m);
        for a in 0..m {
            let mut g = w.row[a];
            for k in 0..=i {
                g += r[i * d + k] * w.v[k * m + a];
            }
            neg_g[i * m + a] = -g;
        }
    }
    Ok(MniwDraw {
        log_const,
        log_det_s,
        log_det_k,
    })
}

/// ln p(Y | Ȳ) of n steps under the MNIW prior with (A, Σ) integrated out (module
/// documentation), given ln|S₀| and the posterior's ln|S_n| and ln|K_n|.
pub(crate) fn log_marginal(
    prior: &MniwPrior,
    d: usize,
    m: usize,
    log_det_s0: f64,
    n: f64,
    draw: &MniwDraw,
) -> f64 {
    use super::special::ln_multivariate_gamma as lmg;
    let df = d as f64;
    let nn = prior.nu0 + n;
    let log_det_k0 = m as f64 * prior.kappa0.ln();
    -0.5 * n * df * std::f64::consts::PI.ln() + lmg(d, 0.5 * nn) - lmg(d, 0.5 * prior.nu0)
        + 0.5 * prior.nu0 * log_det_s0
        - 0.5 * nn * draw.log_det_s
        + 0.5 * df * (log_det_k0 - draw.log_det_k)
}

/// One VAR(r) emission drawn from an MNIW posterior, in plain form.
#[derive(Debug, Clone, PartialEq)]
pub struct ArSample {
    /// A = \[A_1 … A_r\], d × (r·d) row-major: y_t ≈ Σ_j A_j y_{t−j}.
    pub coefficients: Vec<f64>,
    /// Σ, d × d row-major.
    pub covariance: Vec<f64>,
}

/// Draws one VAR(`order`) emission from the MNIW posterior of `prior` given one row-major
/// sequence `data` (`T × d`), its first `order` steps conditioned on. Allocating convenience
/// over the sampler's internal routine; validates inputs.
pub fn sample_mniw_posterior<R: Rng + ?Sized>(
    prior: &MniwPrior,
    order: usize,
    data: &[f64],
    rng: &mut R,
) -> Result<ArSample> {
    let d = prior.dim();
    prior.validate(d)?;
    if !(1..=MAX_AR_ORDER).contains(&order) {
        return Err(invalid(
            "emission",
            format!("autoregressive order {order}: must be in 1..={MAX_AR_ORDER}"),
        ));
    }
    if d == 0 || !data.len().is_multiple_of(d) || data.iter().any(|v| !v.is_finite()) {
        return Err(SegmenterError::InvalidObservations(
            "data must be finite, row-major T × d".into(),
        ));
    }
    let m = order * d;
    let p = d + m;
    let steps = data.len() / d;
    let mut s_xx = vec![0.0; p * p];
    let mut x = vec![0.0; p];
    for t in order..steps {
        for j in 0..=order {
            x[j * d..(j + 1) * d].copy_from_slice(&data[(t - j) * d..(t - j + 1) * d]);
        }
        for a in 0..p {
            for b in 0..p {
                s_xx[a * p + b] += x[a] * x[b];
            }
        }
    }
    let n = steps.saturating_sub(order) as f64;
    let mut scratch = MniwScratch::new(d, m);
    let mut r = vec![0.0; d * d];
    let mut neg_g = vec![0.0; d * m];
    sample_posterior(prior, d, m, n, &s_xx, rng, &mut scratch, &mut r, &mut neg_g)?;
    // A = R⁻¹ G, column by column; Σ = R⁻¹ R⁻ᵀ.
    let mut coefficients = vec![0.0; d * m];
    let mut col = vec![0.0; d];
    for a in 0..m {
        for i in 0..d {
            col[i] = -neg_g[i * m + a];
        }
        linalg::solve_lower_in_place(&r, &mut col, d);
        for i in 0..d {
            coefficients[i * m + a] = col[i];
        }
    }
    let mut rinv = vec![0.0; d * d];
    linalg::invert_lower(&r, &mut rinv, d);
    let mut covariance = vec![0.0; d * d];
    for i in 0..d {
        for j in 0..d {
            covariance[i * d + j] = (0..=i.min(j))
                .map(|k| rinv[i * d + k] * rinv[j * d + k])
                .sum();
        }
    }
    Ok(ArSample {
        coefficients,
        covariance,
    })
}
