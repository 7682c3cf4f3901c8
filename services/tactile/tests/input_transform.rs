//! A model trained with a per-sample input transform (`train --input`) on SYNTHETIC data: the
//! transform is saved in the metadata and applied again after loading (same predictions), a
//! scaled reading gives the same normal, and a reading without a direction is refused with an
//! error by the network and by the service's estimator (no panic). Older model files, which
//! have no transform, load as raw inputs.

use handsync_hand::biotac::BiotacParams;
use handsync_hand::{Finger, HandModel};
use handsync_tactile::dataset::{SyntheticOptions, synthetic_dataset};
use handsync_tactile::{
    Architecture, ContactEstimator, EstimatorConfig, FitOptions, InputTransform, NormalModel,
    Rejection, SavedModel, fit,
};
use nalgebra::SVector;

#[test]
fn transformed_model_round_trips_and_refuses_zero_readings() {
    let d = synthetic_dataset(
        &HandModel::allegro_left(),
        BiotacParams::default(),
        SyntheticOptions {
            samples: 300,
            seed: 11,
            ..Default::default()
        },
    )
    .unwrap();
    let options = FitOptions {
        epochs: 3,
        batch_size: 64,
        input: InputTransform::L2LogNorm,
        ..Default::default()
    };
    let net = fit(Architecture::single(1, 20), &d.samples, &options, |_| {}).unwrap();
    assert_eq!(net.input_transform(), InputTransform::L2LogNorm);
    let norm = net.normalization().unwrap();
    assert_eq!((norm.mean.len(), norm.std.len()), (20, 20));

    let dir = std::env::temp_dir().join(format!("handsync-tactile-input-{}", std::process::id()));
    let json = SavedModel::save(
        &net,
        &dir,
        "l2",
        None,
        (&d.source, &d.sha256, true),
        (None, None),
    )
    .unwrap();
    let text = std::fs::read_to_string(&json).unwrap();
    assert!(text.contains("\"transform\": \"l2-log-norm\""), "{text}");
    let loaded = SavedModel::load(&json).unwrap();
    assert_eq!(
        loaded.metadata.normalization.transform,
        InputTransform::L2LogNorm
    );
    let x: Vec<[f32; 19]> = d.samples.iter().take(4).map(|s| s.electrodes).collect();
    let (mut a, mut b) = (vec![[0f32; 3]; 4], vec![[0f32; 3]; 4]);
    net.predict_into(&x, &mut a).unwrap();
    loaded.net.predict_into(&x, &mut b).unwrap();
    assert_eq!(a, b);

    // a plain L2 model ignores the press's strength entirely
    let l2 = fit(
        Architecture::single(1, 20),
        &d.samples,
        &FitOptions {
            input: InputTransform::L2,
            ..options
        },
        |_| {},
    )
    .unwrap();
    let p = l2.predict(&x[0]).unwrap();
    let q = l2.predict(&x[0].map(|v| v * 1.7)).unwrap();
    for (u, v) in p.iter().zip(&q) {
        assert!((u - v).abs() < 1e-5, "{p:?} vs {q:?}");
    }

    // a zero reading: an error naming the reason, in a batch and one by one
    let err = loaded.net.predict(&[0.0; 19]).unwrap_err().to_string();
    assert!(err.contains("no direction"), "{err}");
    let mut nan = x[1];
    nan[3] = f32::NAN;
    let err = loaded
        .net
        .predict_into(&[x[0], nan], &mut [[0f32; 3]; 2])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("input row 1") && err.contains("not finite"),
        "{err}"
    );

    // the service's estimator: a contact whose tared electrodes are all zero is rejected
    let mut est = ContactEstimator::new(
        Box::new(loaded.net),
        HandModel::allegro_left(),
        EstimatorConfig::default(),
        Some([1000.0; 19]),
        Some(500.0),
    );
    let q = SVector::<f64, 4>::new(0.1, 0.5, 0.4, 0.3);
    match est.step(Finger::Index, &[1000.0; 19], 700.0, &q) {
        Err(Rejection::Model(m)) => assert!(m.contains("no direction"), "{m}"),
        other => panic!("expected a model rejection, got {other:?}"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn model_files_without_a_transform_load_as_raw() {
    let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/tactile"));
    let saved = SavedModel::load(&dir.join("synthetic.json")).unwrap();
    assert_eq!(saved.metadata.normalization.transform, InputTransform::Raw);
    assert_eq!(saved.net.input_transform(), InputTransform::Raw);
}
