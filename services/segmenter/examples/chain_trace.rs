//! Traces one chain on the benchmark's reference data (synthetic: 5 × 2,000 steps, d = 16, a
//! 3-state Gaussian HMM; L = 20, α = γ = 6, κ = 50, NIW μ₀ = 0, κ₀ = 0.25, Ψ₀ = I): every 50
//! sweeps the joint log-likelihood, states used, Hamming error and state occupancies.
//!
//! `IT=2000 NU=2 cargo run --release -p handsync-segmenter --example chain_trace`
//! (`NU`: ν₀ − d, default 2.)

use handsync_segmenter::*;
use rand::SeedableRng;
fn main() {
    let nu_extra: f64 = std::env::var("NU")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2.0);
    let iters: usize = std::env::var("IT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let hmm = GaussianHmm::random(3, 16, 1.0, 0.99, &mut rng);
    let mut seqs = vec![];
    let mut labels = vec![];
    for _ in 0..5 {
        let (y, z) = hmm.sample(2000, &mut rng);
        seqs.push(y);
        labels.push(z);
    }
    let obs = Observations::new(16, seqs).unwrap();
    let s = SamplerSettings {
        truncation: 20,
        iterations: iters,
        burn_in: iters / 2,
        concentrations: Concentrations {
            alpha: 6.0,
            gamma: 6.0,
            kappa: 50.0,
            resample: None,
        },
        emission_prior: EmissionPrior::Explicit(NiwPrior::isotropic(
            16,
            0.25,
            16.0 + nu_extra,
            1.0,
        )),
        emission: Default::default(),
    };
    let mut sm = StickyHdpHmm::new(&obs, &s).unwrap();
    sm.start(trial_rng(0, 0)).unwrap();
    for it in 0..iters {
        let st = sm.step().unwrap();
        if it % 50 == 49 || it == iters - 1 {
            let mut occ = vec![0usize; 20];
            for &k in sm.states() {
                occ[k] += 1;
            }
            let off = sm.offsets();
            let seqs: Vec<Vec<usize>> = (0..5)
                .map(|i| sm.states()[off[i]..off[i + 1]].to_vec())
                .collect();
            let mut o: Vec<usize> = occ.into_iter().filter(|&c| c > 0).collect();
            o.sort();
            o.reverse();
            println!(
                "it {} joint {:.1} used {} hamming {:.4}% occ {:?}",
                it + 1,
                st.joint_log_likelihood,
                st.states_used,
                100.0 * hamming_error(&seqs, &labels).unwrap(),
                o
            );
        }
    }
}
