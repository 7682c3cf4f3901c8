//! Sanity of the Normal-inverse-Wishart posterior draws: sample means match the posterior
//! expectations E[μ] = μₙ and E[Σ] = Ψₙ/(νₙ − d − 1).

use handsync_segmenter::{NiwPrior, sample_niw_posterior};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn posterior(prior: &NiwPrior, data: &[f64]) -> (Vec<f64>, Vec<f64>, f64) {
    let d = prior.dim();
    let n = (data.len() / d) as f64;
    let mut mean = vec![0.0; d];
    for y in data.chunks_exact(d) {
        for i in 0..d {
            mean[i] += y[i] / n.max(1.0);
        }
    }
    let kn = prior.kappa0 + n;
    let nn = prior.nu0 + n;
    let mu_n: Vec<f64> = (0..d)
        .map(|i| (prior.kappa0 * prior.mean[i] + n * mean[i]) / kn)
        .collect();
    let mut psi = prior.scale.clone();
    for y in data.chunks_exact(d) {
        for i in 0..d {
            for j in 0..d {
                psi[i * d + j] += (y[i] - mean[i]) * (y[j] - mean[j]);
            }
        }
    }
    for i in 0..d {
        for j in 0..d {
            psi[i * d + j] +=
                prior.kappa0 * n / kn * (mean[i] - prior.mean[i]) * (mean[j] - prior.mean[j]);
        }
    }
    (mu_n, psi, nn)
}

fn check(prior: &NiwPrior, data: &[f64], draws: usize, tol: f64) {
    let d = prior.dim();
    let (mu_n, psi_n, nu_n) = posterior(prior, data);
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut m = vec![0.0; d];
    let mut s = vec![0.0; d * d];
    for _ in 0..draws {
        let g = sample_niw_posterior(prior, data, &mut rng).unwrap();
        for (acc, v) in m.iter_mut().zip(&g.mean) {
            *acc += v / draws as f64;
        }
        for (acc, v) in s.iter_mut().zip(&g.covariance) {
            *acc += v / draws as f64;
        }
    }
    let denom = nu_n - d as f64 - 1.0;
    for i in 0..d {
        let sd = (psi_n[i * d + i] / denom / (prior.kappa0 + (data.len() / d) as f64)).sqrt();
        assert!(
            (m[i] - mu_n[i]).abs() < 5.0 * sd / (draws as f64).sqrt() + 1e-9,
            "mean {i}: {} vs {}",
            m[i],
            mu_n[i]
        );
        for j in 0..d {
            let e = psi_n[i * d + j] / denom;
            let scale = (psi_n[i * d + i] * psi_n[j * d + j]).sqrt() / denom;
            assert!(
                (s[i * d + j] - e).abs() < tol * scale,
                "Σ[{i}][{j}]: {} vs {e}",
                s[i * d + j]
            );
        }
    }
}

#[test]
fn posterior_means_match_expectations() {
    let mut prior = NiwPrior::isotropic(3, 0.5, 8.0, 2.0);
    prior.mean = vec![1.0, -1.0, 0.5];
    prior.scale[1] = 0.4;
    prior.scale[3] = 0.4;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let data: Vec<f64> = (0..60)
        .flat_map(|_| {
            let a: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
            let b: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
            let c: f64 = rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
            [3.0 + a, -2.0 + 0.5 * a + 0.3 * b, 0.2 * c]
        })
        .collect();
    check(&prior, &data, 4000, 0.05);
}

#[test]
fn without_data_draws_come_from_the_prior() {
    let prior = NiwPrior::isotropic(2, 1.0, 7.0, 4.0);
    check(&prior, &[], 6000, 0.08);
}

#[test]
fn invalid_priors_and_data_are_rejected() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let bad_nu = NiwPrior::isotropic(3, 1.0, 1.5, 1.0);
    assert!(sample_niw_posterior(&bad_nu, &[], &mut rng).is_err());
    let mut not_pd = NiwPrior::isotropic(2, 1.0, 5.0, 1.0);
    not_pd.scale = vec![1.0, 2.0, 2.0, 1.0];
    assert!(sample_niw_posterior(&not_pd, &[], &mut rng).is_err());
    let ok = NiwPrior::isotropic(2, 1.0, 5.0, 1.0);
    assert!(sample_niw_posterior(&ok, &[1.0, f64::NAN], &mut rng).is_err());
    assert!(sample_niw_posterior(&ok, &[1.0, 2.0, 3.0], &mut rng).is_err());
}
