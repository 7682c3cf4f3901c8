//! The synthetic BioTac responds to contact location, direction and force, smoothly and
//! reproducibly, and rejects non-finite input.

use handsync_hand::biotac::{
    BiotacContact, BiotacError, BiotacModel, BiotacParams, ELECTRODE_COUNT,
};
use handsync_hand::{Finger, HandModel};
use nalgebra::Vector3;

fn sensor(seed: u64) -> BiotacModel {
    let hand = HandModel::allegro_left();
    BiotacModel::new(
        hand.fingertip_capsule(Finger::Index),
        Vector3::x(),
        BiotacParams::default(),
        seed,
    )
}

/// Press along the electrode's own inward normal with `force` newtons.
fn press_on(model: &BiotacModel, electrode: usize, force: f64) -> BiotacContact {
    let e = model.layout().electrodes[electrode];
    BiotacContact {
        point: e.position,
        normal: e.normal.into_inner(),
        force: -e.normal.into_inner() * force,
    }
}

fn deltas(model: &BiotacModel, contact: &BiotacContact) -> [f64; ELECTRODE_COUNT] {
    let r = model.expected(Some(contact)).expect("finite");
    let base = model.baselines();
    std::array::from_fn(|i| r.electrodes[i] - base[i])
}

#[test]
fn no_contact_reads_the_baseline() {
    let model = sensor(1);
    let r = model.expected(None).expect("no contact");
    assert_eq!(r.electrodes, model.baselines());
    assert_eq!(r.pressure, model.params().pressure_baseline);
}

#[test]
fn the_pressed_electrode_responds_most_and_monotonically_in_force() {
    let model = sensor(1);
    for target in [0, 5, 13, 18] {
        let mut last = 0.0;
        for force in [0.2, 0.5, 1.0, 2.0, 4.0] {
            let d = deltas(&model, &press_on(&model, target, force));
            let argmax = (0..ELECTRODE_COUNT)
                .max_by(|&a, &b| d[a].total_cmp(&d[b]))
                .unwrap_or(0);
            assert_eq!(argmax, target, "force {force}: {d:?}");
            assert!(d[target] > last, "not increasing in force");
            last = d[target];
        }
    }
}

#[test]
fn pressure_rises_with_normal_force_only() {
    let model = sensor(1);
    let light = model
        .expected(Some(&press_on(&model, 5, 0.5)))
        .unwrap()
        .pressure;
    let hard = model
        .expected(Some(&press_on(&model, 5, 3.0)))
        .unwrap()
        .pressure;
    assert!(hard > light && light > model.params().pressure_baseline);
    // pulling (negative normal force) is not compression
    let mut pull = press_on(&model, 5, 1.0);
    pull.force = -pull.force;
    assert_eq!(
        model.expected(Some(&pull)).unwrap().pressure,
        model.params().pressure_baseline
    );
}

#[test]
fn shear_direction_changes_the_pattern_but_not_the_pressure() {
    let model = sensor(1);
    let base = press_on(&model, 5, 1.0);
    let e = model.layout().electrodes[5];
    let t = e.normal.into_inner().cross(&Vector3::z()).normalize();
    let left = BiotacContact {
        force: base.force + t * 0.5,
        ..base
    };
    let right = BiotacContact {
        force: base.force - t * 0.5,
        ..base
    };
    let (dl, dr) = (deltas(&model, &left), deltas(&model, &right));
    let diff: f64 = dl.iter().zip(&dr).map(|(a, b)| (a - b).abs()).sum();
    assert!(diff > 10.0, "shear direction invisible: {diff}");
    let pl = model.expected(Some(&left)).unwrap().pressure;
    let pr = model.expected(Some(&right)).unwrap().pressure;
    assert!((pl - pr).abs() < 1e-9);
}

#[test]
fn response_is_smooth_in_contact_location() {
    let model = sensor(1);
    let a = model.layout().electrodes[4];
    let b = model.layout().electrodes[8];
    let mut previous: Option<[f64; ELECTRODE_COUNT]> = None;
    for k in 0..=100 {
        let s = k as f64 / 100.0;
        let point = a.position * (1.0 - s) + b.position * s;
        let normal = (a.normal.into_inner() * (1.0 - s) + b.normal.into_inner() * s).normalize();
        let d = deltas(
            &model,
            &BiotacContact {
                point,
                normal,
                force: -normal * 1.5,
            },
        );
        if let Some(p) = previous {
            let step = d
                .iter()
                .zip(&p)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(step < 25.0, "jump of {step} counts at s = {s}");
        }
        previous = Some(d);
    }
}

#[test]
fn noise_is_seeded_and_small() {
    let contact = {
        let m = sensor(0);
        press_on(&m, 2, 1.0)
    };
    let (mut a, mut b, mut c) = (sensor(7), sensor(7), sensor(8));
    let ra = a.read(Some(&contact)).unwrap();
    assert_eq!(ra, b.read(Some(&contact)).unwrap());
    assert_ne!(ra, c.read(Some(&contact)).unwrap());
    let clean = a.expected(Some(&contact)).unwrap();
    for (x, y) in ra.electrodes.iter().zip(&clean.electrodes) {
        assert!((x - y).abs() < 6.0 * a.params().electrode_noise);
    }
}

#[test]
fn non_finite_or_degenerate_contacts_are_rejected() {
    let mut model = sensor(1);
    let good = press_on(&model, 1, 1.0);
    let bad = BiotacContact {
        force: Vector3::new(f64::NAN, 0.0, 0.0),
        ..good
    };
    assert_eq!(model.read(Some(&bad)), Err(BiotacError::NonFinite("force")));
    let bad = BiotacContact {
        point: Vector3::new(0.0, f64::INFINITY, 0.0),
        ..good
    };
    assert_eq!(
        model.expected(Some(&bad)),
        Err(BiotacError::NonFinite("point"))
    );
    let bad = BiotacContact {
        normal: Vector3::zeros(),
        ..good
    };
    assert_eq!(model.expected(Some(&bad)), Err(BiotacError::ZeroNormal));
}
