//! Data sampled from a known Gaussian HMM or switching vector autoregression (synthetic; for
//! tests and benchmarks).

use rand::Rng;
use rand_distr::StandardNormal;

use super::linalg;

/// A Gaussian HMM with known parameters, to sample labelled synthetic sequences from.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianHmm {
    /// Dimension.
    pub dim: usize,
    /// Per-state means (K × d).
    pub means: Vec<Vec<f64>>,
    /// Per-state covariance Cholesky factors (K × d × d, lower, row-major).
    pub chol: Vec<Vec<f64>>,
    /// Transition matrix, rows summing to 1.
    pub transition: Vec<Vec<f64>>,
}

impl GaussianHmm {
    /// K states in d dimensions: means ~ N(0, separation² I), covariances AAᵀ/d + 0.2 I with
    /// A standard normal, self-transition probability `stay` (clamped to [0, 1]), the rest
    /// uniform.
    pub fn random<R: Rng + ?Sized>(
        k: usize,
        d: usize,
        separation: f64,
        stay: f64,
        rng: &mut R,
    ) -> Self {
        let mut means = Vec::with_capacity(k);
        let mut chol = Vec::with_capacity(k);
        for _ in 0..k {
            means.push(
                (0..d)
                    .map(|_| separation * rng.sample::<f64, _>(StandardNormal))
                    .collect(),
            );
            let a: Vec<f64> = (0..d * d)
                .map(|_| rng.sample::<f64, _>(StandardNormal))
                .collect();
            let mut c = vec![0.0; d * d];
            for i in 0..d {
                for j in 0..d {
                    let mut s = 0.0;
                    for m in 0..d {
                        s += a[i * d + m] * a[j * d + m];
                    }
                    c[i * d + j] = s / d as f64 + if i == j { 0.2 } else { 0.0 };
                }
            }
            // A Gram matrix plus 0.2 I is positive definite; a failure would be a bug.
            linalg::cholesky_in_place(&mut c, d).expect("covariance is positive definite");
            chol.push(c);
        }
        let stay = if stay.is_finite() {
            stay.clamp(0.0, 1.0)
        } else {
            1.0
        };
        let off = if k > 1 {
            (1.0 - stay) / (k - 1) as f64
        } else {
            0.0
        };
        let transition = (0..k)
            .map(|i| (0..k).map(|j| if i == j { stay } else { off }).collect())
            .collect();
        Self {
            dim: d,
            means,
            chol,
            transition,
        }
    }

    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.means.len()
    }

    /// Samples `len` steps (first state uniform): the row-major observations and the true
    /// labels.
    pub fn sample<R: Rng + ?Sized>(&self, len: usize, rng: &mut R) -> (Vec<f64>, Vec<usize>) {
        let d = self.dim;
        sample_chain(
            self.num_states(),
            &self.transition,
            d,
            len,
            rng,
            |state, _t, xi, y| {
                let c = &self.chol[state];
                for i in 0..d {
                    let mut s = self.means[state][i];
                    for j in 0..=i {
                        s += c[i * d + j] * xi[j];
                    }
                    y.push(s);
                }
            },
        )
    }
}

/// A switching vector autoregression with known parameters (the generative model of the sticky
/// HDP-AR-HMM): y_t = Σ_{j=1..r} A_j⁽ᶻᵗ⁾ y_{t−j} + e_t, e_t ~ N(0, Σ_{z_t}), lags before the
/// start of a sequence zero. To sample labelled synthetic sequences whose states differ in
/// dynamics, not in level.
#[derive(Debug, Clone, PartialEq)]
pub struct SwitchingVar {
    /// Dimension d.
    pub dim: usize,
    /// Lags r.
    pub order: usize,
    /// Per state, A = \[A_1 … A_r\] (d × r·d, row-major).
    pub coefficients: Vec<Vec<f64>>,
    /// Per state, the Cholesky factor of Σ (d × d, lower, row-major).
    pub noise_chol: Vec<Vec<f64>>,
    /// Transition matrix, rows summing to 1.
    pub transition: Vec<Vec<f64>>,
}

impl SwitchingVar {
    /// A "dance" in the plane after the honeybee benchmark of Fox et al.: three 2-D VAR(1)
    /// states, all of mean zero and isotropic noise of standard deviation `noise_sd`, that
    /// differ only in how the signal moves: turning left (0.99 × rotation by +0.3 rad per
    /// step), turning right (the same, −0.3 rad; the same stationary covariance as the left
    /// turn, so no Gaussian emission separates the two), and a waggle (y₁ persistent at 0.97,
    /// y₂ flipping sign, −0.8). Self-transition probability `stay`, the rest uniform.
    pub fn dance(noise_sd: f64, stay: f64) -> Self {
        let rot = |theta: f64, rho: f64| {
            let (s, c) = theta.sin_cos();
            vec![rho * c, -rho * s, rho * s, rho * c]
        };
        let coefficients = vec![rot(0.3, 0.99), rot(-0.3, 0.99), vec![0.97, 0.0, 0.0, -0.8]];
        let noise_chol = vec![vec![noise_sd, 0.0, 0.0, noise_sd]; 3];
        let stay = if stay.is_finite() {
            stay.clamp(0.0, 1.0)
        } else {
            1.0
        };
        let off = (1.0 - stay) / 2.0;
        let transition = (0..3)
            .map(|i| (0..3).map(|j| if i == j { stay } else { off }).collect())
            .collect();
        Self {
            dim: 2,
            order: 1,
            coefficients,
            noise_chol,
            transition,
        }
    }

    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.coefficients.len()
    }

    /// Samples `len` steps (first state uniform, lags before the start zero): the row-major
    /// observations and the true labels.
    pub fn sample<R: Rng + ?Sized>(&self, len: usize, rng: &mut R) -> (Vec<f64>, Vec<usize>) {
        let (d, r) = (self.dim, self.order);
        sample_chain(
            self.num_states(),
            &self.transition,
            d,
            len,
            rng,
            |state, t, xi, y| {
                let (a, c) = (&self.coefficients[state], &self.noise_chol[state]);
                for i in 0..d {
                    let mut s = 0.0;
                    for lag in 1..=r.min(t) {
                        for j in 0..d {
                            s += a[i * r * d + (lag - 1) * d + j] * y[(t - lag) * d + j];
                        }
                    }
                    for j in 0..=i {
                        s += c[i * d + j] * xi[j];
                    }
                    y.push(s);
                }
            },
        )
    }
}

/// `len` steps of a Markov chain of k states with this transition matrix (first state uniform), each
/// emitting d values: `emit(state, t, ξ, y)` pushes y_t onto y from ξ ~ N(0, I_d) (and the
/// earlier y). The row-major observations and the labels; empty for no states or d = 0.
fn sample_chain<R: Rng + ?Sized>(
    k: usize,
    transition: &[Vec<f64>],
    d: usize,
    len: usize,
    rng: &mut R,
    mut emit: impl FnMut(usize, usize, &[f64], &mut Vec<f64>),
) -> (Vec<f64>, Vec<usize>) {
    if k == 0 || d == 0 {
        return (Vec::new(), Vec::new());
    }
    let mut y = Vec::with_capacity(len * d);
    let mut labels = Vec::with_capacity(len);
    let mut state = rng.random_range(0..k);
    let mut xi = vec![0.0; d];
    for t in 0..len {
        if t > 0 {
            state = next_state(&transition[state], rng);
        }
        for v in xi.iter_mut() {
            *v = rng.sample(StandardNormal);
        }
        emit(state, t, &xi, &mut y);
        labels.push(state);
    }
    (y, labels)
}

/// One step of the Markov chain: the state drawn from `row` (the current state's transition
/// probabilities; the last state takes what rounding leaves).
fn next_state<R: Rng + ?Sized>(row: &[f64], rng: &mut R) -> usize {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    for (j, p) in row.iter().enumerate() {
        acc += p;
        if u < acc {
            return j;
        }
    }
    row.len() - 1
}
