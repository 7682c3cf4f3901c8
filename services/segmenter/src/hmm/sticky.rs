//! The transition side of the weak-limit sticky HDP-HMM (Fox et al. 2011, appendix; the
//! paper's ref. [53]): β ~ Dir(γ/L, …), π_j ~ Dir(αβ + κe_j), auxiliary table counts m_jk,
//! override variables w_j, and the concentration parameters (α+κ, ρ = κ/(α+κ), γ).

use rand::Rng;
use rand_distr::{Beta, Binomial, Distribution, Gamma};

use super::settings::{ConcentrationPriors, Concentrations};
use crate::error::{Result, SegmenterError};

/// Transition probabilities never go below this (keeps ln π finite and the scaled backward
/// recursion away from 0/0; far below any probability the data can distinguish).
pub(crate) const PI_FLOOR: f64 = 1e-200;

fn gamma_draw<R: Rng + ?Sized>(rng: &mut R, shape: f64, rate: f64) -> Result<f64> {
    Gamma::new(shape.max(f64::MIN_POSITIVE), 1.0 / rate)
        .map(|g| g.sample(rng))
        .map_err(|e| SegmenterError::Numerical(format!("Gamma({shape}, rate {rate}): {e}")))
}

fn beta_draw<R: Rng + ?Sized>(rng: &mut R, a: f64, b: f64) -> Result<f64> {
    Beta::new(a.max(f64::MIN_POSITIVE), b.max(f64::MIN_POSITIVE))
        .map(|d| d.sample(rng))
        .map_err(|e| SegmenterError::Numerical(format!("Beta({a}, {b}): {e}")))
}

/// Draws `out ~ Dir(params)` through normalised Gamma(params_k, 1) draws. Entries are floored
/// at `floor` (0 for β); if every draw underflows, the mass goes to the largest parameter.
fn dirichlet<R: Rng + ?Sized>(
    rng: &mut R,
    params: &[f64],
    out: &mut [f64],
    floor: f64,
) -> Result<()> {
    let mut total = 0.0;
    for (o, &a) in out.iter_mut().zip(params) {
        *o = gamma_draw(rng, a, 1.0)?;
        total += *o;
    }
    if total > 0.0 && total.is_finite() {
        for o in out.iter_mut() {
            *o = (*o / total).max(floor);
        }
    } else {
        let best = (0..params.len())
            .max_by(|&a, &b| params[a].total_cmp(&params[b]))
            .unwrap_or(0);
        for (k, o) in out.iter_mut().enumerate() {
            *o = if k == best { 1.0 } else { floor };
        }
    }
    Ok(())
}

/// Transition parameters, counts and auxiliary variables of one sampler.
#[derive(Debug, Clone)]
pub(crate) struct Transitions {
    pub l: usize,
    pub alpha: f64,
    pub kappa: f64,
    pub gamma: f64,
    /// Global state weights β (L).
    pub beta: Vec<f64>,
    /// π, row-major L × L.
    pub pi: Vec<f64>,
    /// πᵀ with rows padded to `lp` (a multiple of 8) entries, for the backward recursion.
    pub pi_t: Vec<f64>,
    pub lp: usize,
    /// ln π.
    pub log_pi: Vec<f64>,
    /// Initial-state distribution π₀ ~ Dir(αβ + n₀) and its log.
    pub pi0: Vec<f64>,
    pub log_pi0: Vec<f64>,
    /// Transition counts n_jk and initial-state counts n₀.
    pub n: Vec<f64>,
    pub n0: Vec<f64>,
    /// Table counts m_jk, override counts w_j, column sums of m̄.
    m: Vec<f64>,
    w: Vec<f64>,
    m_bar_col: Vec<f64>,
    params: Vec<f64>,
}

impl Transitions {
    pub(crate) fn new(l: usize) -> Self {
        let lp = l.div_ceil(8) * 8;
        Self {
            l,
            lp,
            alpha: 1.0,
            kappa: 0.0,
            gamma: 1.0,
            beta: vec![1.0 / l as f64; l],
            pi: vec![0.0; l * l],
            pi_t: vec![0.0; l * lp],
            log_pi: vec![0.0; l * l],
            pi0: vec![0.0; l],
            log_pi0: vec![0.0; l],
            n: vec![0.0; l * l],
            n0: vec![0.0; l],
            m: vec![0.0; l * l],
            w: vec![0.0; l],
            m_bar_col: vec![0.0; l],
            params: vec![0.0; l],
        }
    }

    /// Starts a trial: α, γ, κ from the settings, β and π drawn from their priors.
    pub(crate) fn init<R: Rng + ?Sized>(&mut self, c: &Concentrations, rng: &mut R) -> Result<()> {
        self.alpha = c.alpha;
        self.kappa = c.kappa;
        self.gamma = c.gamma;
        self.n.iter_mut().for_each(|v| *v = 0.0);
        self.n0.iter_mut().for_each(|v| *v = 0.0);
        self.m_bar_col.iter_mut().for_each(|v| *v = 0.0);
        self.sample_beta(rng)?;
        self.sample_pi(rng)
    }

    /// n_jk and n₀ from the state sequences (transitions within each sequence only).
    pub(crate) fn count<'a>(&mut self, sequences: impl Iterator<Item = &'a [usize]>) {
        let l = self.l;
        self.n.iter_mut().for_each(|v| *v = 0.0);
        self.n0.iter_mut().for_each(|v| *v = 0.0);
        for z in sequences {
            if let Some(&first) = z.first() {
                self.n0[first] += 1.0;
            }
            for pair in z.windows(2) {
                self.n[pair[0] * l + pair[1]] += 1.0;
            }
        }
    }

    /// ln p(z | β, α, κ) with the rows π_j (and π₀) integrated out: a Dirichlet-multinomial
    /// per row, ln Γ(α+κ) − ln Γ(α+κ+n_j·) + Σ_k [ln Γ(a_jk + n_jk) − ln Γ(a_jk)] with
    /// a_jk = αβ_k + κδ_jk (and a_k = αβ_k for the initial states).
    pub(crate) fn log_collapsed_sequence(&self) -> f64 {
        use super::special::ln_gamma;
        let l = self.l;
        let row = |counts: &[f64], diag: Option<usize>| {
            let total: f64 = counts.iter().sum();
            if total == 0.0 {
                return 0.0;
            }
            let conc = self.alpha + if diag.is_some() { self.kappa } else { 0.0 };
            let mut s = ln_gamma(conc) - ln_gamma(conc + total);
            for (k, &n) in counts.iter().enumerate() {
                if n > 0.0 {
                    let a = (self.alpha * self.beta[k]
                        + if diag == Some(k) { self.kappa } else { 0.0 })
                    .max(f64::MIN_POSITIVE);
                    s += ln_gamma(a + n) - ln_gamma(a);
                }
            }
            s
        };
        let mut s = row(&self.n0, None);
        for j in 0..l {
            s += row(&self.n[j * l..(j + 1) * l], Some(j));
        }
        s
    }

    /// One Gibbs pass over the transition side given the counts: m (CRP), w (overrides),
    /// the concentrations (when priors are given), β, π and π₀.
    pub(crate) fn resample<R: Rng + ?Sized>(
        &mut self,
        priors: Option<&ConcentrationPriors>,
        rng: &mut R,
    ) -> Result<()> {
        self.sample_tables(rng)?;
        if let Some(p) = priors {
            self.sample_concentrations(p, rng)?;
        }
        self.sample_beta(rng)?;
        self.sample_pi(rng)
    }

    /// m_jk = Σ_{i<n_jk} Bernoulli((αβ_k + κδ_jk)/(i + αβ_k + κδ_jk)) (CRP table counts);
    /// w_j ~ Binomial(m_jj, ρ/(ρ + β_j(1 − ρ))); m̄_jj = m_jj − w_j.
    fn sample_tables<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<()> {
        let l = self.l;
        let rho = if self.alpha + self.kappa > 0.0 {
            self.kappa / (self.alpha + self.kappa)
        } else {
            0.0
        };
        self.m_bar_col.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..l {
            for k in 0..l {
                let count = self.n[j * l + k] as u64;
                let conc = self.alpha * self.beta[k] + if j == k { self.kappa } else { 0.0 };
                let mut tables = 0u64;
                for i in 0..count {
                    if rng.random::<f64>() * (i as f64 + conc) < conc {
                        tables += 1;
                    }
                }
                self.m[j * l + k] = tables as f64;
            }
            let mjj = self.m[j * l + j] as u64;
            let p = rho / (rho + self.beta[j] * (1.0 - rho));
            let w = if mjj > 0 && p > 0.0 {
                Binomial::new(mjj, p.min(1.0))
                    .map_err(|e| SegmenterError::Numerical(format!("Binomial: {e}")))?
                    .sample(rng)
            } else {
                0
            };
            self.w[j] = w as f64;
            for k in 0..l {
                let m_bar = self.m[j * l + k] - if j == k { self.w[j] } else { 0.0 };
                self.m_bar_col[k] += m_bar;
            }
        }
        Ok(())
    }

    /// α+κ, ρ and γ by auxiliary variables (Fox et al. 2011 appendix; Teh et al. 2006 §A;
    /// Escobar & West 1995):
    /// r_j ~ Beta(α+κ+1, n_j·), s_j ~ Bern(n_j·/(n_j·+α+κ)),
    /// α+κ ~ Gamma(a + m·· − Σs_j, b − Σ ln r_j); ρ ~ Beta(c + Σw_j, d + m·· − Σw_j);
    /// η ~ Beta(γ+1, m̄··), ζ ~ Bern(m̄··/(m̄··+γ)), γ ~ Gamma(a' + K̄ − ζ, b' − ln η) with K̄
    /// the number of states with m̄_·k > 0.
    fn sample_concentrations<R: Rng + ?Sized>(
        &mut self,
        p: &ConcentrationPriors,
        rng: &mut R,
    ) -> Result<()> {
        let l = self.l;
        let m_total: f64 = self.m.iter().sum();
        let w_total: f64 = self.w.iter().sum();
        let mut c0 = self.alpha + self.kappa;
        for _ in 0..p.inner_iterations {
            let (mut sum_log_r, mut sum_s) = (0.0, 0.0);
            for j in 0..l {
                let nj: f64 = self.n[j * l..(j + 1) * l].iter().sum();
                if nj > 0.0 {
                    sum_log_r += beta_draw(rng, c0 + 1.0, nj)?.ln();
                    if rng.random::<f64>() * (nj + c0) < nj {
                        sum_s += 1.0;
                    }
                }
            }
            c0 = gamma_draw(
                rng,
                p.alpha_plus_kappa.0 + m_total - sum_s,
                p.alpha_plus_kappa.1 - sum_log_r,
            )?;
        }
        let rho = beta_draw(rng, p.rho.0 + w_total, p.rho.1 + m_total - w_total)?;
        self.alpha = (c0 * (1.0 - rho)).max(f64::MIN_POSITIVE);
        self.kappa = c0 * rho;

        let m_bar_total: f64 = self.m_bar_col.iter().sum();
        let k_bar = self.m_bar_col.iter().filter(|&&v| v > 0.0).count() as f64;
        let mut gamma = self.gamma;
        for _ in 0..p.inner_iterations {
            gamma = if m_bar_total > 0.0 {
                let eta = beta_draw(rng, gamma + 1.0, m_bar_total)?;
                let zeta = if rng.random::<f64>() * (m_bar_total + gamma) < m_bar_total {
                    1.0
                } else {
                    0.0
                };
                gamma_draw(rng, p.gamma.0 + k_bar - zeta, p.gamma.1 - eta.ln())?
            } else {
                gamma_draw(rng, p.gamma.0, p.gamma.1)?
            };
        }
        self.gamma = gamma.max(f64::MIN_POSITIVE);
        Ok(())
    }

    /// β ~ Dir(γ/L + m̄_·1, …, γ/L + m̄_·L).
    fn sample_beta<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<()> {
        let g = self.gamma / self.l as f64;
        for (p, &m) in self.params.iter_mut().zip(&self.m_bar_col) {
            *p = g + m;
        }
        dirichlet(rng, &self.params, &mut self.beta, 0.0)
    }

    /// π_j ~ Dir(αβ + κe_j + n_j·), π₀ ~ Dir(αβ + n₀); refreshes πᵀ, ln π, ln π₀.
    fn sample_pi<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<()> {
        let l = self.l;
        for j in 0..l {
            for k in 0..l {
                self.params[k] = self.alpha * self.beta[k]
                    + if j == k { self.kappa } else { 0.0 }
                    + self.n[j * l + k];
            }
            dirichlet(
                rng,
                &self.params,
                &mut self.pi[j * l..(j + 1) * l],
                PI_FLOOR,
            )?;
        }
        for k in 0..l {
            self.params[k] = self.alpha * self.beta[k] + self.n0[k];
        }
        dirichlet(rng, &self.params, &mut self.pi0, PI_FLOOR)?;
        for j in 0..l {
            for k in 0..l {
                let p = self.pi[j * l + k];
                self.pi_t[k * self.lp + j] = p;
                self.log_pi[j * l + k] = p.ln();
            }
        }
        for (lp, &p) in self.log_pi0.iter_mut().zip(&self.pi0) {
            *lp = p.ln();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn dirichlet_mean_matches_parameters() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let params = [1.0, 2.0, 7.0];
        let mut out = [0.0; 3];
        let mut mean = [0.0; 3];
        let n = 4000;
        for _ in 0..n {
            dirichlet(&mut rng, &params, &mut out, 0.0).unwrap();
            for k in 0..3 {
                mean[k] += out[k] / n as f64;
            }
        }
        for k in 0..3 {
            assert!((mean[k] - params[k] / 10.0).abs() < 0.01, "{mean:?}");
        }
    }

    #[test]
    fn sticky_rows_favour_self_transitions_and_counts() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut tr = Transitions::new(4);
        let c = Concentrations {
            alpha: 1.0,
            gamma: 1.0,
            kappa: 100.0,
            resample: None,
        };
        tr.init(&c, &mut rng).unwrap();
        for j in 0..4 {
            assert!(
                tr.pi[j * 4 + j] > 0.5,
                "row {j}: {:?}",
                &tr.pi[j * 4..j * 4 + 4]
            );
            let s: f64 = tr.pi[j * 4..j * 4 + 4].iter().sum();
            assert!((s - 1.0).abs() < 1e-12);
        }
        let z = [0usize, 0, 0, 1, 1, 2];
        tr.count(std::iter::once(&z[..]));
        assert_eq!(tr.n[0], 2.0);
        assert_eq!(tr.n[1], 1.0);
        assert_eq!(tr.n[4 + 1], 1.0);
        assert_eq!(tr.n0[0], 1.0);
        // Tables never exceed customers, overrides never exceed diagonal tables.
        tr.resample(Some(&ConcentrationPriors::default()), &mut rng)
            .unwrap();
        for i in 0..16 {
            assert!(tr.m[i] <= tr.n[i]);
            assert!(tr.n[i] == 0.0 || tr.m[i] >= 1.0);
        }
        for j in 0..4 {
            assert!(tr.w[j] <= tr.m[j * 4 + j]);
        }
        assert!(tr.alpha > 0.0 && tr.kappa >= 0.0 && tr.gamma > 0.0);
    }
}
