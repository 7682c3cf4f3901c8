//! Settings of the sticky HDP-HMM: concentrations, the emission model (Gaussian or
//! autoregressive) and its prior.

use crate::error::{Result, invalid};

/// Concentration parameters of the sticky HDP-HMM (Fox et al. 2011), fixed or resampled.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Concentrations {
    /// α: concentration of each transition row π_j around the global weights β.
    pub alpha: f64,
    /// γ: concentration of the global weights β ~ Dir(γ/L, …, γ/L).
    pub gamma: f64,
    /// κ: self-transition bias ("stickiness") added to π_jj.
    pub kappa: f64,
    /// Priors for resampling (α+κ, ρ = κ/(α+κ), γ); `None` keeps α, γ, κ fixed (as pyhsmm's
    /// `WeakLimitStickyHDPHMM` with given values does). With priors, α, γ, κ above are the
    /// starting values of every trial.
    pub resample: Option<ConcentrationPriors>,
}

/// Gamma/Beta priors of the concentration parameters (Fox et al. 2011, appendix; auxiliary
/// variable scheme of Teh et al. 2006 / Escobar & West 1995). Gamma priors are (shape, rate).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ConcentrationPriors {
    /// α+κ ~ Gamma(shape, rate).
    pub alpha_plus_kappa: (f64, f64),
    /// γ ~ Gamma(shape, rate).
    pub gamma: (f64, f64),
    /// ρ ~ Beta(c, d).
    pub rho: (f64, f64),
    /// Auxiliary-variable sweeps per Gibbs iteration for α+κ and γ.
    pub inner_iterations: usize,
}

impl Default for ConcentrationPriors {
    /// Vague choices of this crate (not taken from the paper, which gives none): α+κ and γ
    /// Gamma(1, 0.01); ρ Beta(10, 1), i.e. a prior mean stickiness ρ ≈ 0.91.
    fn default() -> Self {
        Self {
            alpha_plus_kappa: (1.0, 0.01),
            gamma: (1.0, 0.01),
            rho: (10.0, 1.0),
            inner_iterations: 10,
        }
    }
}

/// Normal-inverse-Wishart prior of one state's Gaussian emission:
/// Σ ~ IW(Ψ₀, ν₀), μ | Σ ~ N(μ₀, Σ/κ₀).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NiwPrior {
    /// μ₀ (length d).
    pub mean: Vec<f64>,
    /// κ₀ > 0: pseudo-count of the mean.
    pub kappa0: f64,
    /// ν₀ > d − 1: degrees of freedom.
    pub nu0: f64,
    /// Ψ₀: d × d symmetric positive-definite scale, row-major.
    pub scale: Vec<f64>,
}

impl NiwPrior {
    /// μ₀ = 0, Ψ₀ = ψ·I (pyhsmm's usual `mu_0 = 0, sigma_0 = I` is `psi = 1`).
    pub fn isotropic(dim: usize, kappa0: f64, nu0: f64, psi: f64) -> Self {
        let mut scale = vec![0.0; dim * dim];
        for i in 0..dim {
            scale[i * dim + i] = psi;
        }
        Self {
            mean: vec![0.0; dim],
            kappa0,
            nu0,
            scale,
        }
    }

    /// Dimension d.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Checks sizes, finiteness, κ₀ > 0, ν₀ > d − 1 and symmetric positive definiteness of Ψ₀.
    pub fn validate(&self, dim: usize) -> Result<()> {
        if self.mean.len() != dim {
            return Err(invalid(
                "emission_prior.mean",
                format!("length {} but data dimension is {dim}", self.mean.len()),
            ));
        }
        if self.scale.len() != dim * dim {
            return Err(invalid(
                "emission_prior.scale",
                format!("{} values, expected {}", self.scale.len(), dim * dim),
            ));
        }
        if self.mean.iter().chain(&self.scale).any(|v| !v.is_finite()) {
            return Err(invalid("emission_prior", "non-finite value"));
        }
        if !(self.kappa0 > 0.0 && self.kappa0.is_finite()) {
            return Err(invalid(
                "emission_prior.kappa0",
                "must be positive and finite",
            ));
        }
        if !(self.nu0 > dim as f64 - 1.0 && self.nu0.is_finite()) {
            return Err(invalid(
                "emission_prior.nu0",
                format!("must exceed d − 1 = {}", dim as f64 - 1.0),
            ));
        }
        for i in 0..dim {
            for j in 0..i {
                let (a, b) = (self.scale[i * dim + j], self.scale[j * dim + i]);
                if (a - b).abs() > 1e-9 * (a.abs() + b.abs() + 1.0) {
                    return Err(invalid("emission_prior.scale", "not symmetric"));
                }
            }
        }
        let mut l = self.scale.clone();
        if super::linalg::cholesky_in_place(&mut l, dim).is_err() {
            return Err(invalid("emission_prior.scale", "not positive definite"));
        }
        Ok(())
    }
}

/// How the emission prior is chosen.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum EmissionPrior {
    /// An explicit NIW prior.
    Explicit(NiwPrior),
    /// Empirical-Bayes default: μ₀ = data mean, ν₀ = d + 1 + `dof_extra`, κ₀ as given, and Ψ₀
    /// such that E\[Σ\] = Ψ₀/(ν₀ − d − 1) = `covariance_fraction` × diag(data variance). A larger
    /// `dof_extra` holds state covariances closer to that guess (broader, fewer states).
    FromData {
        /// κ₀, the prior's pseudo-count on the mean.
        kappa0: f64,
        /// E\[Σ\] as a fraction of the data's per-dimension variance.
        covariance_fraction: f64,
        /// ν₀ − (d + 1).
        dof_extra: f64,
    },
}

impl Default for EmissionPrior {
    fn default() -> Self {
        EmissionPrior::FromData {
            kappa0: 0.25,
            covariance_fraction: 0.5,
            dof_extra: 1.0,
        }
    }
}

/// Most lags an autoregressive emission may use ([`EmissionModel::Autoregressive`]).
pub const MAX_AR_ORDER: usize = 2;

/// What a state emits.
///
/// * `Gaussian`: y_t ~ N(μ_k, Σ_k) with a normal-inverse-Wishart prior (the sticky HDP-HMM).
/// * `Autoregressive { order: r }`: switching vector autoregression, the sticky HDP-AR-HMM of
///   Fox et al. (2009/2011, "Nonparametric Bayesian learning of switching linear dynamical
///   systems"): y_t = Σ_{j=1..r} A_j⁽ᵏ⁾ y_{t−j} + e_t, e_t ~ N(0, Σ_k), with a
///   matrix-normal inverse-Wishart prior on (A⁽ᵏ⁾ = \[A_1 … A_r\], Σ_k) (the math: module
///   `hmm::mniw`). States differ by how the signal moves rather than where it sits.
///   1 ≤ r ≤ [`MAX_AR_ORDER`]. The first r steps of each sequence are conditioned on (their
///   lags do not exist): they carry no emission likelihood and enter no statistics.
///
/// In JSON (settings, outcomes) it is the string the CLI and the wire use: `"gaussian"` or
/// `"ar:R"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum EmissionModel {
    /// Full-covariance Gaussian emissions (the default).
    #[default]
    Gaussian,
    /// Switching VAR(r) emissions.
    Autoregressive {
        /// r, the number of lags (1 ≤ r ≤ [`MAX_AR_ORDER`]).
        order: usize,
    },
}

impl EmissionModel {
    /// Lags r (0 for Gaussian emissions).
    pub fn order(self) -> usize {
        match self {
            EmissionModel::Gaussian => 0,
            EmissionModel::Autoregressive { order } => order,
        }
    }

    /// Refuses an autoregressive order outside 1..=[`MAX_AR_ORDER`].
    pub fn validate(self) -> Result<()> {
        match self {
            EmissionModel::Gaussian => Ok(()),
            EmissionModel::Autoregressive { order } if (1..=MAX_AR_ORDER).contains(&order) => {
                Ok(())
            }
            EmissionModel::Autoregressive { order } => Err(invalid(
                "emission",
                format!("autoregressive order {order}: must be in 1..={MAX_AR_ORDER}"),
            )),
        }
    }
}

impl std::fmt::Display for EmissionModel {
    /// `gaussian` or `ar:R`, the form its `FromStr` reads.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EmissionModel::Gaussian => write!(f, "gaussian"),
            EmissionModel::Autoregressive { order } => write!(f, "ar:{order}"),
        }
    }
}

impl From<EmissionModel> for String {
    fn from(m: EmissionModel) -> String {
        m.to_string()
    }
}

impl TryFrom<String> for EmissionModel {
    type Error = crate::error::SegmenterError;

    fn try_from(s: String) -> Result<Self> {
        s.parse()
    }
}

impl std::str::FromStr for EmissionModel {
    type Err = crate::error::SegmenterError;

    /// Parses `gaussian` or `ar:R` (R in 1..=[`MAX_AR_ORDER`]).
    fn from_str(s: &str) -> Result<Self> {
        let model = match s.trim() {
            "gaussian" => EmissionModel::Gaussian,
            other => {
                let order = other
                    .strip_prefix("ar:")
                    .and_then(|r| r.parse::<usize>().ok())
                    .ok_or_else(|| {
                        invalid(
                            "emission",
                            format!(
                                "`{s}`: expected `gaussian` or `ar:R` (R = 1..={MAX_AR_ORDER})"
                            ),
                        )
                    })?;
                EmissionModel::Autoregressive { order }
            }
        };
        model.validate()?;
        Ok(model)
    }
}

/// Settings of one sampler run (one trial).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SamplerSettings {
    /// L: truncation level of the weak-limit approximation (upper bound on states).
    pub truncation: usize,
    /// Gibbs iterations per trial (the paper: 2,000).
    pub iterations: usize,
    /// Iterations before the trial starts keeping its best sample (by joint log-likelihood).
    pub burn_in: usize,
    /// α, γ, κ and their optional priors.
    pub concentrations: Concentrations,
    /// Emission prior. For [`EmissionModel::Autoregressive`] it gives the matrix-normal
    /// inverse-Wishart prior: Σ ~ IW(Ψ₀, ν₀) as here, A | Σ ~ MN(0, Σ, (κ₀I)⁻¹); μ₀ is unused.
    pub emission_prior: EmissionPrior,
    /// Gaussian or autoregressive emissions (absent in older JSON: Gaussian).
    #[serde(default)]
    pub emission: EmissionModel,
}

impl Default for SamplerSettings {
    /// L = 20, α = γ = 6, κ = 50 (the reference benchmark's values), resampled with
    /// [`ConcentrationPriors::default`], 2,000 iterations, best sample kept after 1,000.
    fn default() -> Self {
        Self {
            truncation: 20,
            iterations: 2000,
            burn_in: 1000,
            concentrations: Concentrations {
                alpha: 6.0,
                gamma: 6.0,
                kappa: 50.0,
                resample: Some(ConcentrationPriors::default()),
            },
            emission_prior: EmissionPrior::default(),
            emission: EmissionModel::Gaussian,
        }
    }
}

fn positive(name: &'static str, v: f64) -> Result<()> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(invalid(name, format!("{v} must be positive and finite")))
    }
}

impl SamplerSettings {
    /// Checks every setting against its valid range for data of dimension `dim`.
    pub fn validate(&self, dim: usize) -> Result<()> {
        self.emission.validate()?;
        if !(1..=1000).contains(&self.truncation) {
            return Err(invalid("truncation", "must be in 1..=1000"));
        }
        if self.iterations == 0 {
            return Err(invalid("iterations", "must be at least 1"));
        }
        if self.burn_in >= self.iterations {
            return Err(invalid("burn_in", "must be smaller than iterations"));
        }
        let c = &self.concentrations;
        positive("concentrations.alpha", c.alpha)?;
        positive("concentrations.gamma", c.gamma)?;
        if !(c.kappa >= 0.0 && c.kappa.is_finite()) {
            return Err(invalid("concentrations.kappa", "must be non-negative"));
        }
        if let Some(p) = &c.resample {
            positive("alpha_plus_kappa shape", p.alpha_plus_kappa.0)?;
            positive("alpha_plus_kappa rate", p.alpha_plus_kappa.1)?;
            positive("gamma shape", p.gamma.0)?;
            positive("gamma rate", p.gamma.1)?;
            positive("rho c", p.rho.0)?;
            positive("rho d", p.rho.1)?;
            if p.inner_iterations == 0 {
                return Err(invalid("inner_iterations", "must be at least 1"));
            }
        }
        match &self.emission_prior {
            EmissionPrior::Explicit(p) => p.validate(dim)?,
            EmissionPrior::FromData {
                kappa0,
                covariance_fraction,
                dof_extra,
            } => {
                positive("emission_prior.kappa0", *kappa0)?;
                positive("emission_prior.covariance_fraction", *covariance_fraction)?;
                positive("emission_prior.dof_extra", *dof_extra)?;
            }
        }
        Ok(())
    }
}
