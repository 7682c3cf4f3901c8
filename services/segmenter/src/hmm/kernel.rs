//! The sampler's hot loops: Gaussian (or autoregressive-Gaussian) log-likelihoods of every
//! state at every step, the backward message recursion, and the sufficient statistics.
//!
//! Each loop is written once as an `#[inline(always)]` body and instantiated for the portable
//! target and, chosen at run time, for AVX2+FMA and AVX-512 (x86-64). Every output element is
//! computed by the same sequence of correctly rounded operations (`mul_add` is a fused
//! multiply-add on every path; no reassociated reductions), so all paths give **bit-identical**
//! results: a trial re-run on a machine with other vector units reproduces the same chain.
//! The kernel's `exp` is the crate's own pure-arithmetic one ([`super::fastexp`]); only the
//! few `ln` calls and `rand_distr`'s Gamma/Beta draws go through libm, so bit-for-bit equality
//! across machines needs the same build and platform libm.

/// Largest block of steps processed at once; the padded timeline is a multiple of it.
pub(crate) const STEP_BLOCK: usize = 64;

use super::fastexp::exp_nonpositive;

/// Instruction set the hot loops run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// Portable code (no run-time feature use).
    Portable,
    /// x86-64 AVX2 + FMA.
    Avx2Fma,
    /// x86-64 AVX-512F (+ AVX2, FMA).
    Avx512,
}

impl Isa {
    /// The best instruction set this CPU supports.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Isa::Avx2Fma;
            }
        }
        Isa::Portable
    }

    /// Whether this CPU can run `self`.
    pub fn supported(self) -> bool {
        match self {
            Isa::Portable => true,
            Isa::Avx2Fma => matches!(Isa::detect(), Isa::Avx2Fma | Isa::Avx512),
            Isa::Avx512 => Isa::detect() == Isa::Avx512,
        }
    }
}

/// Runs a kernel on the instruction set `isa` names: each arm's expression compiled inside a
/// `#[target_feature]` function for AVX-512F + AVX2 + FMA or AVX2 + FMA (x86-64), or plain
/// for the portable path, over the same named arguments (`name: type = value`). The arms may
/// differ (e.g. in the block size).
macro_rules! on_isa {
    ($isa:expr, ($($arg:ident: $ty:ty = $val:expr),* $(,)?) -> $ret:ty,
     avx512 => $avx512:expr, avx2 => $avx2:expr, portable => $portable:expr $(,)?) => {{
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f,avx2,fma")]
        fn avx512($($arg: $ty),*) -> $ret {
            $avx512
        }
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        fn avx2($($arg: $ty),*) -> $ret {
            $avx2
        }
        match $isa {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Isa::Avx512` is only selected (by `detect`, or by callers checking
            // `supported`) on CPUs that report AVX-512F, AVX2 and FMA.
            Isa::Avx512 => unsafe { avx512($($val),*) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above, for AVX2 and FMA.
            Isa::Avx2Fma => unsafe { avx2($($val),*) },
            _ => {
                $(let $arg: $ty = $val;)*
                $portable
            }
        }
    }};
}

/// The emission parameters of all L states, in the kernel's layout.
pub(crate) struct StateGaussians<'a> {
    pub d: usize,
    pub l: usize,
    /// L lower-triangular precision factors R_k (Σ_k⁻¹ = R_kᵀR_k), each d × d row-major.
    pub r: &'a [f64],
    /// b_k = R_k μ_k, L × d.
    pub b: &'a [f64],
    /// −(d/2) ln 2π + ln det R_k, L.
    pub log_const: &'a [f64],
    /// m: regressors per step after the d observed values (autoregressive emissions: the
    /// stacked lags ȳ_t, m = r·d; 0 for Gaussian emissions).
    pub lags: usize,
    /// −G_k = −R_k A_k, L × d × m (empty when m = 0).
    pub neg_g: &'a [f64],
}

/// Log-likelihoods `ll[t·L + k] = c_k − ½‖R_k y_t − G_k ȳ_t − b_k‖²` (Gaussian emissions:
/// m = 0, ln N(y_t; μ_k, Σ_k) with b_k = R_k μ_k; autoregressive: b_k = 0,
/// ln N(y_t; A_k ȳ_t, Σ_k)), their row maxima and the shifted likelihoods
/// `lik[t·L + k] = exp(ll − max_t)`, for the padded timeline `y_dm` (dimension-major,
/// `(d + m) × tp`: rows 0..d the observations, rows d..d+m the lags; `tp` a multiple of
/// [`STEP_BLOCK`]). Work: L × tp × (d(d+3)/2 + d·m) fused multiply-adds.
pub(crate) fn log_likelihoods(
    isa: Isa,
    g: &StateGaussians<'_>,
    y_dm: &[f64],
    tp: usize,
    ll: &mut [f64],
    lik: &mut [f64],
    row_max: &mut [f64],
) {
    debug_assert_eq!(tp % STEP_BLOCK, 0);
    on_isa!(
        isa,
        (
            g: &StateGaussians<'_> = g,
            y: &[f64] = y_dm,
            tp: usize = tp,
            ll: &mut [f64] = ll,
            lik: &mut [f64] = lik,
            mx: &mut [f64] = row_max,
        ) -> (),
        avx512 => loglik_body::<64>(g, y, tp, ll, lik, mx),
        avx2 => loglik_body::<32>(g, y, tp, ll, lik, mx),
        portable => loglik_body::<8>(g, y, tp, ll, lik, mx),
    )
}

#[inline(always)]
fn loglik_body<const B: usize>(
    g: &StateGaussians<'_>,
    y_dm: &[f64],
    tp: usize,
    ll: &mut [f64],
    lik: &mut [f64],
    row_max: &mut [f64],
) {
    let (d, l, m) = (g.d, g.l, g.lags);
    let mut t0 = 0;
    while t0 < tp {
        let mut mx = [f64::NEG_INFINITY; B];
        for k in 0..l {
            let r = &g.r[k * d * d..(k + 1) * d * d];
            let b = &g.b[k * d..(k + 1) * d];
            let mut acc = [0.0f64; B];
            for i in 0..d {
                let mut z = [-b[i]; B];
                let row = &r[i * d..i * d + i + 1];
                for (j, &c) in row.iter().enumerate() {
                    let yj = &y_dm[j * tp + t0..j * tp + t0 + B];
                    for t in 0..B {
                        z[t] = c.mul_add(yj[t], z[t]);
                    }
                }
                if m > 0 {
                    let lag_row = &g.neg_g[(k * d + i) * m..(k * d + i + 1) * m];
                    for (j, &c) in lag_row.iter().enumerate() {
                        let xj = &y_dm[(d + j) * tp + t0..(d + j) * tp + t0 + B];
                        for t in 0..B {
                            z[t] = c.mul_add(xj[t], z[t]);
                        }
                    }
                }
                for t in 0..B {
                    acc[t] = z[t].mul_add(z[t], acc[t]);
                }
            }
            let c = g.log_const[k];
            for t in 0..B {
                let v = (-0.5f64).mul_add(acc[t], c);
                ll[(t0 + t) * l + k] = v;
                mx[t] = if v > mx[t] { v } else { mx[t] };
            }
        }
        row_max[t0..t0 + B].copy_from_slice(&mx);
        for (t, &m) in (t0..t0 + B).zip(mx.iter()) {
            let row = &ll[t * l..(t + 1) * l];
            let out = &mut lik[t * l..(t + 1) * l];
            for (o, &v) in out.iter_mut().zip(row) {
                *o = exp_nonpositive(v - m);
            }
        }
        t0 += B;
    }
}

/// Below this, a step's `w_t` is rescaled in the log domain so the recursion never divides
/// by zero or loses every path to underflow.
const RESCUE_BELOW: f64 = 1e-100;

/// One sequence's slice of the likelihood buffers.
pub(crate) struct SequenceLikelihoods<'a> {
    /// `T_s × L` log-likelihoods.
    pub ll: &'a [f64],
    /// `T_s` row maxima of `ll`.
    pub row_max: &'a [f64],
    /// `T_s × L` shifted likelihoods exp(ll − max), overwritten with w_t.
    pub lik: &'a mut [f64],
}

/// Backward messages of one sequence (scaled; Fox et al. 2011 appendix, blocked sampler
/// step 1): b_T = 1, b_{t−1}(j) ∝ Σ_k π_jk p(y_t | k) b_t(k). Overwrites `lik` in place with
/// `w_t ∝ lik_t ∘ b_t`, what forward sampling needs: p(z_t = k | z_{t−1} = j, y) ∝ π_jk w_t(k).
/// `pi_t` is πᵀ with rows padded to `lp ≥ L` entries (column k of π contiguous, zeros after
/// L) so the inner loop has no remainder. Returns ln p(y_{1:T} | π, θ) − ln Σ_k π0_k w_0(k),
/// i.e. the sum of the log normalisers and row maxima. `b`, `b_new`: `lp`-long scratch.
pub(crate) fn backward_messages(
    isa: Isa,
    l: usize,
    pi_t: &[f64],
    seq: SequenceLikelihoods<'_>,
    b: &mut [f64],
    b_new: &mut [f64],
) -> f64 {
    on_isa!(
        isa,
        (
            l: usize = l,
            p: &[f64] = pi_t,
            s: SequenceLikelihoods<'_> = seq,
            b: &mut [f64] = b,
            n: &mut [f64] = b_new,
        ) -> f64,
        avx512 => backward_body(l, p, s, b, n),
        avx2 => backward_body(l, p, s, b, n),
        portable => backward_body(l, p, s, b, n),
    )
}

/// w_t = lik_t ∘ b_t, rescaled from the log domain when every entry is tiny; returns the
/// log of the factor divided out.
#[inline(always)]
fn weigh(w: &mut [f64], b: &[f64], ll: &[f64], row_max: f64) -> f64 {
    let mut wmax = 0.0f64;
    for (wk, bk) in w.iter_mut().zip(b) {
        *wk *= bk;
        if *wk > wmax {
            wmax = *wk;
        }
    }
    if wmax > RESCUE_BELOW {
        return 0.0;
    }
    let mut top = f64::NEG_INFINITY;
    for (wk, (&bk, &lk)) in w.iter_mut().zip(b.iter().zip(ll)) {
        *wk = if bk > 0.0 {
            (lk - row_max) + bk.ln()
        } else {
            f64::NEG_INFINITY
        };
        top = top.max(*wk);
    }
    for wk in w.iter_mut() {
        *wk = (*wk - top).exp();
    }
    top
}

/// Dispatches on the padded width so the message vectors live in registers for the usual L.
#[inline(always)]
fn backward_body(
    l: usize,
    pi_t: &[f64],
    seq: SequenceLikelihoods<'_>,
    b: &mut [f64],
    b_new: &mut [f64],
) -> f64 {
    match b.len() {
        8 => backward_fixed::<8>(l, pi_t, seq, b),
        16 => backward_fixed::<16>(l, pi_t, seq, b),
        24 => backward_fixed::<24>(l, pi_t, seq, b),
        32 => backward_fixed::<32>(l, pi_t, seq, b),
        40 => backward_fixed::<40>(l, pi_t, seq, b),
        48 => backward_fixed::<48>(l, pi_t, seq, b),
        _ => backward_dynamic(l, pi_t, seq, b, b_new),
    }
}

#[inline(always)]
fn backward_fixed<const LP: usize>(
    l: usize,
    pi_t: &[f64],
    seq: SequenceLikelihoods<'_>,
    b_out: &mut [f64],
) -> f64 {
    let SequenceLikelihoods { ll, row_max, lik } = seq;
    let steps = lik.len() / l;
    let mut b = [1.0f64; LP];
    let mut log_norm: f64 = row_max.iter().sum();
    for t in (1..steps).rev() {
        let w = &mut lik[t * l..(t + 1) * l];
        log_norm += weigh(w, &b, &ll[t * l..(t + 1) * l], row_max[t]);
        let mut b_new = [0.0f64; LP];
        for (k, &c) in w.iter().enumerate() {
            if c != 0.0 {
                let col = &pi_t[k * LP..(k + 1) * LP];
                for j in 0..LP {
                    b_new[j] = col[j].mul_add(c, b_new[j]);
                }
            }
        }
        let s: f64 = b_new.iter().sum();
        let inv = 1.0 / s;
        for j in 0..LP {
            b[j] = b_new[j] * inv;
        }
        log_norm += s.ln();
    }
    log_norm += weigh(&mut lik[0..l], &b, &ll[0..l], row_max[0]);
    b_out.copy_from_slice(&b);
    log_norm
}

#[inline(always)]
fn backward_dynamic(
    l: usize,
    pi_t: &[f64],
    seq: SequenceLikelihoods<'_>,
    b: &mut [f64],
    b_new: &mut [f64],
) -> f64 {
    let SequenceLikelihoods { ll, row_max, lik } = seq;
    let steps = lik.len() / l;
    let lp = b.len();
    b.iter_mut().for_each(|v| *v = 1.0);
    let mut log_norm: f64 = row_max.iter().sum();
    for t in (1..steps).rev() {
        let w = &mut lik[t * l..(t + 1) * l];
        log_norm += weigh(w, b, &ll[t * l..(t + 1) * l], row_max[t]);
        b_new.iter_mut().for_each(|v| *v = 0.0);
        for (k, &c) in w.iter().enumerate() {
            if c != 0.0 {
                let col = &pi_t[k * lp..(k + 1) * lp];
                for (o, &p) in b_new.iter_mut().zip(col) {
                    *o = p.mul_add(c, *o);
                }
            }
        }
        let s: f64 = b_new.iter().sum();
        let inv = 1.0 / s;
        for (o, &v) in b.iter_mut().zip(b_new.iter()) {
            *o = v * inv;
        }
        log_norm += s.ln();
    }
    log_norm += weigh(&mut lik[0..l], b, &ll[0..l], row_max[0]);
    log_norm
}

/// Sufficient statistics of every state from the state sequence `z` over the row-major
/// observations `y_rm` (`T × d`): counts, Σy (L × d) and Σyyᵀ (L × d × d, full rows, which
/// vectorise better than the triangle). Buffers are zeroed first.
pub(crate) fn sufficient_statistics(
    isa: Isa,
    d: usize,
    z: &[usize],
    y_rm: &[f64],
    counts: &mut [f64],
    sum: &mut [f64],
    sum_sq: &mut [f64],
) {
    on_isa!(
        isa,
        (
            d: usize = d,
            z: &[usize] = z,
            y: &[f64] = y_rm,
            c: &mut [f64] = counts,
            s: &mut [f64] = sum,
            q: &mut [f64] = sum_sq,
        ) -> (),
        avx512 => stats_body(d, z, y, c, s, q),
        avx2 => stats_body(d, z, y, c, s, q),
        portable => stats_body(d, z, y, c, s, q),
    )
}

/// Runs of equal states are accumulated in registers first (a state sequence is piecewise
/// constant), then added to the state's totals.
#[inline(always)]
fn stats_body(
    d: usize,
    z: &[usize],
    y_rm: &[f64],
    counts: &mut [f64],
    sum: &mut [f64],
    sum_sq: &mut [f64],
) {
    counts.iter_mut().for_each(|v| *v = 0.0);
    sum.iter_mut().for_each(|v| *v = 0.0);
    sum_sq.iter_mut().for_each(|v| *v = 0.0);
    let mut start = 0;
    while start < z.len() {
        let k = z[start];
        let mut end = start + 1;
        while end < z.len() && z[end] == k {
            end += 1;
        }
        let run = &y_rm[start * d..end * d];
        counts[k] += (end - start) as f64;
        let s = &mut sum[k * d..(k + 1) * d];
        for y in run.chunks_exact(d) {
            for (a, &v) in s.iter_mut().zip(y) {
                *a += v;
            }
        }
        let q = &mut sum_sq[k * d * d..(k + 1) * d * d];
        match d {
            // 32, 48: VAR(1), VAR(2) statistics rows of 16-dim ψ.
            48 => run_outer::<48>(run, q),
            32 => run_outer::<32>(run, q),
            16 => run_outer::<16>(run, q),
            8 => run_outer::<8>(run, q),
            4 => run_outer::<4>(run, q),
            _ => {
                for y in run.chunks_exact(d) {
                    for (i, &yi) in y.iter().enumerate() {
                        let row = &mut q[i * d..(i + 1) * d];
                        for (a, &yj) in row.iter_mut().zip(y) {
                            *a = yi.mul_add(yj, *a);
                        }
                    }
                }
            }
        }
        start = end;
    }
}

/// q += Σ_t y_t y_tᵀ over one run, one row at a time with the row accumulator in registers.
#[inline(always)]
fn run_outer<const D: usize>(run: &[f64], q: &mut [f64]) {
    for i in 0..D {
        let mut acc = [0.0f64; D];
        for y in run.chunks_exact(D) {
            let yi = y[i];
            for j in 0..D {
                acc[j] = yi.mul_add(y[j], acc[j]);
            }
        }
        for (a, v) in q[i * D..(i + 1) * D].iter_mut().zip(acc) {
            *a += v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// The run-wise statistics equal a naive per-step accumulation, on every instruction
        /// set, for dimensions with and without a fixed-size path.
        #[test]
        fn statistics_match_a_naive_sum(
            d in prop::sample::select(vec![1usize, 3, 4, 8, 16, 32, 48]),
            z in prop::collection::vec(0usize..3, 1..40),
            seed in 0u64..1000,
        ) {
            let t = z.len();
            let y: Vec<f64> = (0..t * d).map(|i| ((i as u64 * 2654435761 + seed) % 1000) as f64 / 250.0 - 2.0).collect();
            let mut counts = vec![0.0; 3];
            let mut sum = vec![0.0; 3 * d];
            let mut sq = vec![0.0; 3 * d * d];
            for isa in [Isa::Portable, Isa::detect()] {
                sufficient_statistics(isa, d, &z, &y, &mut counts, &mut sum, &mut sq);
                for k in 0..3 {
                    let rows: Vec<&[f64]> = (0..t).filter(|&s| z[s] == k).map(|s| &y[s * d..(s + 1) * d]).collect();
                    prop_assert_eq!(counts[k], rows.len() as f64);
                    for i in 0..d {
                        let e: f64 = rows.iter().map(|r| r[i]).sum();
                        prop_assert!((sum[k * d + i] - e).abs() < 1e-9);
                        for j in 0..d {
                            let e: f64 = rows.iter().map(|r| r[i] * r[j]).sum();
                            prop_assert!((sq[k * d * d + i * d + j] - e).abs() < 1e-9);
                        }
                    }
                }
            }
        }
    }
}
