//! Switching VAR(r) emissions (the sticky HDP-AR-HMM, Fox et al.): the MNIW posterior against
//! its closed form, and segmentation of sequences sampled from a known switching VAR(1) whose
//! states share one mean (zero) and differ only in their dynamics, where Gaussian emissions
//! fail.

use std::sync::atomic::AtomicBool;

use handsync_segmenter::{
    EmissionModel, MAX_AR_ORDER, MniwPrior, Observations, ProtocolSettings, SamplerSettings,
    SegmenterError, SwitchingVar, hamming_error, merge_minor_states, run_protocol, run_trial,
    sample_mniw_posterior,
};
use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A one-state VAR(1) in the plane: 0.9 × rotation by 0.3 rad, noise sd 0.5.
fn single_var(theta: f64) -> SwitchingVar {
    let (s, c) = theta.sin_cos();
    SwitchingVar {
        dim: 2,
        order: 1,
        coefficients: vec![vec![0.9 * c, -0.9 * s, 0.9 * s, 0.9 * c]],
        noise_chol: vec![vec![0.5, 0.0, 0.1, 0.4]],
        transition: vec![vec![1.0]],
    }
}

/// E\[A\] = M_n, E\[Σ\] = S_n/(ν_n − d − 1) and K_n, computed independently with nalgebra from
/// the regression matrices Y (n × d) and X (n × r·d, rows ȳ_tᵀ).
fn closed_form(
    prior: &MniwPrior,
    order: usize,
    data: &[f64],
    d: usize,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let steps = data.len() / d;
    let n = steps - order;
    let m = order * d;
    let y = DMatrix::from_fn(n, d, |t, i| data[(t + order) * d + i]);
    let x = DMatrix::from_fn(n, m, |t, a| {
        let (lag, j) = (a / d + 1, a % d);
        data[(t + order - lag) * d + j]
    });
    let kn = x.transpose() * &x + DMatrix::identity(m, m) * prior.kappa0;
    let kn_inv = kn.clone().try_inverse().unwrap();
    let mn = y.transpose() * &x * &kn_inv;
    let s0 = DMatrix::from_row_slice(d, d, &prior.scale);
    let sn = s0 + y.transpose() * &y - &mn * &kn * mn.transpose();
    let e_sigma = sn / (prior.nu0 + n as f64 - d as f64 - 1.0);
    (mn, e_sigma, kn_inv)
}

#[test]
fn mniw_posterior_draws_average_to_the_closed_form() {
    let prior = MniwPrior {
        kappa0: 2.0,
        nu0: 6.0,
        scale: vec![1.0, 0.2, 0.2, 0.5],
    };
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (data, _) = single_var(0.3).sample(60, &mut rng);
    for order in 1..=MAX_AR_ORDER {
        let (mn, e_sigma, kn_inv) = closed_form(&prior, order, &data, 2);
        let draws = 4000;
        let m = 2 * order;
        let mut a_mean = vec![0.0; 2 * m];
        let mut s_mean = [0.0; 4];
        for _ in 0..draws {
            let s = sample_mniw_posterior(&prior, order, &data, &mut rng).unwrap();
            for (acc, v) in a_mean.iter_mut().zip(&s.coefficients) {
                *acc += v / draws as f64;
            }
            for (acc, v) in s_mean.iter_mut().zip(&s.covariance) {
                *acc += v / draws as f64;
            }
        }
        for i in 0..2 {
            for a in 0..m {
                // sd of A_ia given Σ is √(Σ_ii (K_n⁻¹)_aa); 5 Monte-Carlo standard errors.
                let sd = (e_sigma[(i, i)] * kn_inv[(a, a)]).sqrt();
                let tol = 5.0 * sd / (draws as f64).sqrt();
                assert!(
                    (a_mean[i * m + a] - mn[(i, a)]).abs() < tol,
                    "r = {order}, A[{i}][{a}]: {} vs M_n {} (tolerance {tol})",
                    a_mean[i * m + a],
                    mn[(i, a)]
                );
            }
            for j in 0..2 {
                let scale = (e_sigma[(i, i)] * e_sigma[(j, j)]).sqrt();
                assert!(
                    (s_mean[i * 2 + j] - e_sigma[(i, j)]).abs() < 0.05 * scale,
                    "r = {order}, Σ[{i}][{j}]: {} vs {}",
                    s_mean[i * 2 + j],
                    e_sigma[(i, j)]
                );
            }
        }
    }
}

#[test]
fn with_many_steps_the_posterior_finds_the_true_dynamics() {
    let truth = single_var(-0.4);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (data, _) = truth.sample(20_000, &mut rng);
    let prior = MniwPrior {
        kappa0: 0.25,
        nu0: 4.0,
        scale: vec![1.0, 0.0, 0.0, 1.0],
    };
    let s = sample_mniw_posterior(&prior, 1, &data, &mut rng).unwrap();
    for (got, want) in s.coefficients.iter().zip(&truth.coefficients[0]) {
        assert!((got - want).abs() < 0.02, "A: {:?}", s.coefficients);
    }
    // Σ = C Cᵀ of the generating Cholesky factor [0.5 0; 0.1 0.4].
    let sigma = [0.25, 0.05, 0.05, 0.17];
    for (got, want) in s.covariance.iter().zip(&sigma) {
        assert!((got - want).abs() < 0.02, "Σ: {:?}", s.covariance);
    }
    // AR(2) on VAR(1) data: A_1 as before, A_2 ≈ 0.
    let s = sample_mniw_posterior(&prior, 2, &data, &mut rng).unwrap();
    for i in 0..2 {
        for j in 0..2 {
            let (a1, a2) = (s.coefficients[i * 4 + j], s.coefficients[i * 4 + 2 + j]);
            assert!(
                (a1 - truth.coefficients[0][i * 2 + j]).abs() < 0.03,
                "A_1: {a1}"
            );
            assert!(a2.abs() < 0.03, "A_2: {a2}");
        }
    }
}

/// 4 sequences × 250 steps of [`SwitchingVar::dance`], standardised as the service does.
fn dance(seed: u64) -> (Observations, Vec<Vec<usize>>) {
    let truth = SwitchingVar::dance(0.5, 0.98);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut seqs, mut labels) = (Vec::new(), Vec::new());
    for _ in 0..4 {
        let (y, z) = truth.sample(250, &mut rng);
        seqs.push(y);
        labels.push(z);
    }
    (Observations::new(2, seqs).unwrap().standardized(), labels)
}

fn settings(emission: EmissionModel) -> SamplerSettings {
    SamplerSettings {
        truncation: 8,
        iterations: 120,
        burn_in: 60,
        emission,
        ..SamplerSettings::default()
    }
}

/// (Hamming error, states used, states covering ≥ 1 % of the steps) of the best of 2 trials.
fn segment(
    obs: &Observations,
    labels: &[Vec<usize>],
    emission: EmissionModel,
) -> (f64, usize, usize) {
    let protocol = ProtocolSettings {
        trials: 2,
        seed: 3,
        threads: 2,
        progress_every: 1000,
    };
    let out = run_protocol(
        obs,
        &settings(emission),
        &protocol,
        &|_| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    let h = hamming_error(&out.best.state_sequences, labels).unwrap();
    let (_, kept) = merge_minor_states(&out.best.state_sequences, 0.01);
    (h, out.best.states_used, kept.len())
}

#[test]
fn autoregressive_emissions_find_states_that_differ_only_in_dynamics() {
    for seed in [21, 22] {
        let (obs, labels) = dance(seed);
        let (h_ar, used_ar, kept_ar) =
            segment(&obs, &labels, EmissionModel::Autoregressive { order: 1 });
        let (h_g, used_g, _) = segment(&obs, &labels, EmissionModel::Gaussian);
        eprintln!(
            "seed {seed}: AR(1) {:.2} % with {used_ar} states ({kept_ar} ≥ 1 %); Gaussian {:.2} % with {used_g} states",
            100.0 * h_ar,
            100.0 * h_g
        );
        assert!(h_ar < 0.05, "seed {seed}: AR(1) Hamming error {h_ar}");
        assert_eq!(kept_ar, 3, "seed {seed}: AR(1) states ≥ 1 %");
        assert!(used_ar <= 4, "seed {seed}: AR(1) states used {used_ar}");
        assert!(h_g > 0.3, "seed {seed}: Gaussian Hamming error {h_g}");
        assert!(used_g > 3, "seed {seed}: Gaussian states used {used_g}");
    }
}

#[test]
fn second_order_emissions_also_find_them() {
    let (obs, labels) = dance(23);
    let (h, used, kept) = segment(&obs, &labels, EmissionModel::Autoregressive { order: 2 });
    assert!(h < 0.05, "AR(2) Hamming error {h}");
    assert_eq!(kept, 3, "AR(2) states ≥ 1 % (used {used})");
}

#[test]
fn an_autoregressive_trial_is_reproducible() {
    let (obs, _) = dance(24);
    let mut s = settings(EmissionModel::Autoregressive { order: 2 });
    s.iterations = 20;
    s.burn_in = 10;
    let no = AtomicBool::new(false);
    let a = run_trial(&obs, &s, 5, 1, &mut |_| {}, &no).unwrap();
    let b = run_trial(&obs, &s, 5, 1, &mut |_| {}, &no).unwrap();
    assert_eq!(a, b);
    let c = run_trial(&obs, &s, 5, 2, &mut |_| {}, &no).unwrap();
    assert_ne!(a.joint_log_likelihood, c.joint_log_likelihood);
}

#[test]
fn emission_models_parse_and_bad_orders_are_refused() {
    assert_eq!(
        "gaussian".parse::<EmissionModel>().unwrap(),
        EmissionModel::Gaussian
    );
    for order in 1..=MAX_AR_ORDER {
        let m: EmissionModel = format!("ar:{order}").parse().unwrap();
        assert_eq!(m, EmissionModel::Autoregressive { order });
        assert_eq!(m.to_string(), format!("ar:{order}"));
    }
    for bad in ["ar:0", "ar:3", "ar:", "ar:x", "AR", "gauss"] {
        let e = bad.parse::<EmissionModel>().unwrap_err();
        assert!(
            matches!(
                e,
                SegmenterError::InvalidSetting {
                    name: "emission",
                    ..
                }
            ),
            "{bad}: {e}"
        );
    }
    let e = "ar:3".parse::<EmissionModel>().unwrap_err().to_string();
    assert!(e.contains("must be in 1..=2"), "{e}");
    // Settings built in code are checked too, before anything is allocated.
    let (obs, _) = dance(25);
    let no = AtomicBool::new(false);
    for order in [0, 3] {
        let s = settings(EmissionModel::Autoregressive { order });
        let e = run_trial(&obs, &s, 0, 0, &mut |_| {}, &no).unwrap_err();
        assert!(e.to_string().contains("autoregressive order"), "{e}");
    }
    // Settings JSON from before the field existed means Gaussian.
    let mut json = serde_json::to_value(SamplerSettings::default()).unwrap();
    json.as_object_mut().unwrap().remove("emission");
    let back: SamplerSettings = serde_json::from_value(json).unwrap();
    assert_eq!(back.emission, EmissionModel::Gaussian);
    // In JSON the model is the CLI's and the wire's string; a bad one is refused on reading.
    let ar = SamplerSettings {
        emission: EmissionModel::Autoregressive { order: 2 },
        ..SamplerSettings::default()
    };
    let mut json = serde_json::to_value(&ar).unwrap();
    assert_eq!(json["emission"], "ar:2");
    assert_eq!(
        serde_json::from_value::<SamplerSettings>(json.clone()).unwrap(),
        ar
    );
    json["emission"] = "ar:7".into();
    assert!(serde_json::from_value::<SamplerSettings>(json).is_err());
}
