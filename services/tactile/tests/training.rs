//! Training on SYNTHETIC data (the hand crate's BioTac forward model): the network learns the
//! normal far better than the best constant guess; the Table IV report has both splits; a saved
//! model reloads to the same predictions and a tampered weights file is refused.

use handsync_hand::HandModel;
use handsync_hand::biotac::BiotacParams;
use handsync_tactile::dataset::{SyntheticOptions, synthetic_dataset};
use handsync_tactile::{
    Architecture, FitOptions, NormalModel, SavedModel, TrainOptions, angle_deg, fit,
    mean_angle_error, train_report,
};

fn data(n: usize, seed: u64) -> handsync_tactile::Dataset {
    synthetic_dataset(
        &HandModel::allegro_left(),
        BiotacParams::default(),
        SyntheticOptions {
            samples: n,
            seed,
            ..Default::default()
        },
    )
    .unwrap()
}

const SMALL: Architecture = Architecture::single(1, 50);

fn quick() -> FitOptions {
    FitOptions {
        epochs: 40,
        batch_size: 64,
        learning_rate: 5e-3,
        ..Default::default()
    }
}

#[test]
fn synthetic_data_is_labelled_and_learnable() {
    let train = data(800, 1);
    let test = data(300, 2);
    assert!(train.synthetic && train.source.contains("SYNTHETIC"));
    let net = fit(SMALL, &train.samples, &quick(), |_| {}).unwrap();
    let err = mean_angle_error(&net, &test.samples).unwrap();
    // best constant guess: the mean normal
    let mut m = [0f32; 3];
    for s in &test.samples {
        for (a, v) in m.iter_mut().zip(s.normal) {
            *a += v;
        }
    }
    let constant: f64 = test
        .samples
        .iter()
        .map(|s| angle_deg(m, s.normal))
        .sum::<f64>()
        / test.samples.len() as f64;
    assert!(
        err < 0.4 * constant,
        "net {err:.1}° vs constant {constant:.1}°"
    );
    // outputs are unit length
    let n = net.predict(&test.samples[0].electrodes).unwrap();
    assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-5);
}

#[test]
fn report_has_random_and_blocked_splits() {
    let d = data(400, 3);
    let options = TrainOptions {
        folds: 2,
        architecture: SMALL,
        fit: FitOptions {
            epochs: 10,
            ..quick()
        },
        progress: false,
        ..Default::default()
    };
    let (report, _net) = train_report(&d, &options).unwrap();
    assert_eq!(report.random.folds, 2);
    assert_eq!(report.blocked.folds, 2);
    for r in [&report.random, &report.blocked] {
        assert!(r.train.mean.is_finite() && r.test.mean.is_finite());
        assert!(r.train.mean > 0.0 && r.test.mean > 0.0);
    }
    let table = report.to_table();
    assert!(table.contains("random") && table.contains("blocked") && table.contains("SYNTHETIC"));
}

#[test]
fn saved_model_round_trips_and_detects_tampering() {
    let d = data(300, 4);
    let net = fit(
        SMALL,
        &d.samples,
        &FitOptions {
            epochs: 3,
            ..quick()
        },
        |_| {},
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("handsync-tactile-save-{}", std::process::id()));
    let json = SavedModel::save(
        &net,
        &dir,
        "m",
        None,
        (&d.source, &d.sha256, true),
        (None, None),
    )
    .unwrap();
    let loaded = SavedModel::load(&json).unwrap();
    assert_eq!(loaded.metadata.architecture, SMALL);
    assert!(loaded.metadata.synthetic_data);
    assert_eq!(loaded.metadata.data_sha256, d.sha256);
    for s in d.samples.iter().take(20) {
        assert_eq!(
            net.predict(&s.electrodes).unwrap(),
            loaded.net.predict(&s.electrodes).unwrap()
        );
    }
    let weights = dir.join("m.safetensors");
    let mut bytes = std::fs::read(&weights).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 0x55;
    std::fs::write(&weights, bytes).unwrap();
    let err = SavedModel::load(&json).unwrap_err();
    assert!(err.to_string().contains("sha256"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ensemble_trains_predicts_unit_normals_and_round_trips() {
    let train = data(600, 5);
    let test = data(200, 6);
    let arch = Architecture {
        members: 3,
        ..SMALL
    };
    assert_eq!(arch.parameter_count(), 3 * SMALL.parameter_count());
    let net = fit(arch, &train.samples, &quick(), |_| {}).unwrap();
    let single = fit(SMALL, &train.samples, &quick(), |_| {}).unwrap();
    let e_ens = mean_angle_error(&net, &test.samples).unwrap();
    let e_one = mean_angle_error(&single, &test.samples).unwrap();
    // not a claim that it is better on this tiny set: that it learned as well as one network
    assert!(
        e_ens < 1.5 * e_one,
        "ensemble {e_ens:.2}° vs single {e_one:.2}°"
    );
    let x: Vec<[f32; 19]> = test.samples.iter().take(4).map(|s| s.electrodes).collect();
    let mut out = vec![[0f32; 3]; 4];
    net.predict_into(&x, &mut out).unwrap();
    for n in &out {
        assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-5);
    }
    let dir = std::env::temp_dir().join(format!("handsync-tactile-ens-{}", std::process::id()));
    let json = SavedModel::save(
        &net,
        &dir,
        "ens",
        None,
        (&train.source, &train.sha256, true),
        (None, None),
    )
    .unwrap();
    let loaded = SavedModel::load(&json).unwrap();
    assert_eq!(loaded.metadata.architecture, arch);
    let mut again = vec![[0f32; 3]; 4];
    loaded.net.predict_into(&x, &mut again).unwrap();
    assert_eq!(out, again);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn augmentation_and_early_stopping_train_and_bad_options_are_refused() {
    let train = data(500, 7);
    let test = data(200, 8);
    let options = FitOptions {
        gain_std: 0.1,
        drift_std: 2.0,
        noise_std: 0.05,
        weight_decay: 1e-5,
        validation_fraction: 0.2,
        ..quick()
    };
    let net = fit(SMALL, &train.samples, &options, |_| {}).unwrap();
    let e = mean_angle_error(&net, &test.samples).unwrap();
    assert!(e.is_finite() && e < 30.0, "{e}");
    for bad in [
        FitOptions {
            drift_std: -1.0,
            ..quick()
        },
        FitOptions {
            noise_std: f64::NAN,
            ..quick()
        },
        FitOptions {
            validation_fraction: 0.95,
            ..quick()
        },
    ] {
        assert!(fit(SMALL, &train.samples, &bad, |_| {}).is_err());
    }
}
