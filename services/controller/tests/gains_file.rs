//! Saving and loading the adaptive gains (Algorithm 1: the next trial's initial guess).

use handsync_controller::{
    AdaptiveGains, ControllerError, GAINS_FORMAT, gains_from_json, gains_to_json, load_gains,
    save_gains,
};

fn sample() -> [AdaptiveGains; 4] {
    let mut g = [AdaptiveGains::default(); 4];
    for (f, gi) in g.iter_mut().enumerate() {
        gi.psi_zeta =
            nalgebra::SMatrix::from_fn(|i, j| (f * 100 + i * 10 + j) as f64 * 0.001 - 0.2);
        gi.psi_r = nalgebra::Matrix4::from_fn(|i, j| (f + i) as f64 * 0.01 - (j as f64) * 0.003);
    }
    g
}

#[test]
fn roundtrip_through_a_file() {
    let dir =
        std::env::temp_dir().join(format!("handsync-controller-gains-{}", std::process::id()));
    let path = dir.join("controller").join("adaptive_gains.json");
    let g = sample();
    save_gains(&path, &g, "test").unwrap();
    let back = load_gains(&path).unwrap();
    assert_eq!(back, g);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rejects_wrong_shapes_nan_and_foreign_files() {
    let text = gains_to_json(&sample(), "").unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // A short row.
    let mut short = v.clone();
    short["fingers"][1]["psi_zeta"][2]
        .as_array_mut()
        .unwrap()
        .pop();
    assert!(matches!(
        gains_from_json(&short.to_string()),
        Err(ControllerError::WrongSize {
            what: "psi_zeta",
            expected: 8,
            got: 7
        })
    ));
    // Three fingers.
    let mut three = v.clone();
    three["fingers"].as_array_mut().unwrap().pop();
    assert!(matches!(
        gains_from_json(&three.to_string()),
        Err(ControllerError::WrongSize { .. })
    ));
    // A null where a number belongs (JSON's only way to write NaN) fails to parse.
    let mut null = v.clone();
    null["fingers"][0]["psi_r"][0][0] = serde_json::Value::Null;
    assert!(matches!(
        gains_from_json(&null.to_string()),
        Err(ControllerError::Parse(_))
    ));
    // An overflowing literal parses as infinity in some parsers; ours rejects it either way.
    let inf = text.replacen("-0.2", "1e999", 1);
    assert!(gains_from_json(&inf).is_err());
    // Wrong format tag.
    v["format"] = serde_json::Value::String("something/else".into());
    assert!(gains_from_json(&v.to_string()).is_err());
    assert!(text.contains(GAINS_FORMAT));
    // Refuses to save non-finite gains.
    let mut bad = sample();
    bad[2].psi_r[(1, 1)] = f64::NAN;
    assert!(matches!(
        gains_to_json(&bad, ""),
        Err(ControllerError::NonFinite(_))
    ));
    // Missing file.
    assert!(matches!(
        load_gains(std::path::Path::new("/nonexistent/handsync/gains.json")),
        Err(ControllerError::Io { .. })
    ));
}
