//! The service's pipeline without a bus, on the committed SYNTHETIC model
//! (models/tactile/synthetic.json): contacts produced by the hand crate's BioTac forward model at
//! a known joint configuration come back as contact frames in the palm frame (Eq. 28) close to
//! the true normal; no pressure means no contact; bad electrodes are rejected.

use handsync_hand::biotac::{BiotacContact, BiotacModel, BiotacParams};
use handsync_hand::{Finger, HandModel};
use handsync_tactile::{ContactEstimate, ContactEstimator, EstimatorConfig, Rejection, SavedModel};
use nalgebra::{SVector, Vector3};

fn estimator() -> ContactEstimator {
    let saved = SavedModel::load(&default_model_dir().join("synthetic.json")).unwrap();
    assert!(saved.metadata.synthetic_data);
    let rest = saved.metadata.electrode_rest.clone().map(|r| {
        let mut a = [0.0; 19];
        for (x, v) in a.iter_mut().zip(r) {
            *x = f64::from(v);
        }
        a
    });
    ContactEstimator::new(
        Box::new(saved.net),
        HandModel::allegro_left(),
        EstimatorConfig::default(),
        rest,
        saved.metadata.pressure_rest,
    )
}

#[test]
fn synthetic_contacts_give_palm_frame_normals() {
    let hand = HandModel::allegro_left();
    let mut est = estimator();
    let q = SVector::<f64, 4>::new(0.1, 0.5, 0.4, 0.3);
    let finger = Finger::Middle;
    let capsule = hand.fingertip_capsule(finger);
    let mut sensor = BiotacModel::new(capsule, Vector3::x(), BiotacParams::default(), 9);
    let pose = hand.fingertip_pose(finger, &q);
    let axis = capsule.axis.into_inner();
    let mut errors = Vec::new();
    for (k, dir) in [
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(1.0, 0.4, 0.0),
        Vector3::new(1.0, -0.4, 0.2),
        Vector3::new(0.6, 0.0, 0.8),
        Vector3::new(0.8, 0.3, 0.5),
    ]
    .iter()
    .enumerate()
    {
        // a point on the capsule with outward normal along `dir` (cylinder or cap)
        let n = dir.normalize();
        let point = if n.dot(&axis) > 0.0 {
            capsule.center + axis * capsule.half_length + n * capsule.radius
        } else {
            capsule.center + n * capsule.radius
        };
        let reading = sensor
            .read(Some(&BiotacContact {
                point,
                normal: n,
                force: -n * (1.0 + 0.3 * k as f64),
            }))
            .unwrap();
        let out = est
            .step(finger, &reading.electrodes, reading.pressure, &q)
            .unwrap();
        let ContactEstimate::InContact { frame, .. } = out else {
            panic!("contact {k} not detected: {out:?}");
        };
        let truth = pose.rotation * n;
        errors.push(frame.normal.angle(&truth).to_degrees());
        assert!(frame.normal.dot(&frame.tangent).abs() < 1e-9);
        // the contact point is on this fingertip (within a few cm of the fingertip site)
        assert!((frame.point - pose.translation.vector).norm() < 0.05);
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    eprintln!("palm-frame normal errors (deg): {errors:.2?}");
    assert!(mean < 15.0, "palm-frame normal errors {errors:?}");
}

#[test]
fn no_pressure_is_no_contact_and_bad_frames_are_rejected() {
    let mut est = estimator();
    let hand = HandModel::allegro_left();
    let q = SVector::<f64, 4>::zeros();
    let sensor = BiotacModel::new(
        hand.fingertip_capsule(Finger::Index),
        Vector3::x(),
        BiotacParams::default(),
        1,
    );
    let rest = sensor.expected(None).unwrap();
    assert_eq!(
        est.step(Finger::Index, &rest.electrodes, rest.pressure, &q),
        Ok(ContactEstimate::NoContact)
    );
    let mut nan = rest.electrodes;
    nan[4] = f64::NAN;
    assert!(matches!(
        est.step(Finger::Index, &nan, rest.pressure, &q),
        Err(Rejection::NonFinite { electrode: Some(4) })
    ));
    let mut high = rest.electrodes;
    high[7] = 5000.0;
    assert!(matches!(
        est.step(Finger::Index, &high, rest.pressure, &q),
        Err(Rejection::OutOfRange { electrode: 7, .. })
    ));
    assert!(matches!(
        est.step(Finger::Index, &rest.electrodes[..18], rest.pressure, &q),
        Err(Rejection::WrongSize(18))
    ));
}

/// The repository's `models/tactile/`.
fn default_model_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/tactile")
}
