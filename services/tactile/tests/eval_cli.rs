//! `handsync-tactile eval` run as a binary on a small SYNTHETIC recording written in the test's
//! temp dir: the labels are the model's own predictions turned by known angles (1°, 2°, … 10°),
//! so the printed mean, sd, median, p90 and count are known exactly; bad files give an error
//! message and exit status 1, not a panic.

use std::path::{Path, PathBuf};
use std::process::Command;

use handsync_hand::HandModel;
use handsync_hand::biotac::BiotacParams;
use handsync_tactile::dataset::{SyntheticOptions, synthetic_dataset};
use handsync_tactile::{Architecture, FitOptions, NormalModel, SavedModel, fit};
use nalgebra::Vector3;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "handsync-tactile-eval-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn header() -> String {
    let mut h: Vec<String> = (1..=19).map(|i| format!("e{i}")).collect();
    h.extend(["nx", "ny", "nz"].map(String::from));
    h.join(",")
}

/// A small model (SYNTHETIC training data) saved in `dir`, and ten SYNTHETIC readings.
fn model_and_readings(dir: &Path) -> (PathBuf, Vec<[f32; 19]>) {
    let data = synthetic_dataset(
        &HandModel::allegro_left(),
        BiotacParams::default(),
        SyntheticOptions {
            samples: 200,
            seed: 11,
            ..Default::default()
        },
    )
    .unwrap();
    let options = FitOptions {
        epochs: 2,
        batch_size: 64,
        ..Default::default()
    };
    let net = fit(Architecture::single(1, 20), &data.samples, &options, |_| {}).unwrap();
    let json = SavedModel::save(
        &net,
        dir,
        "tiny",
        None,
        (&data.source, &data.sha256, true),
        (None, None),
    )
    .unwrap();
    let readings = data.samples.iter().take(10).map(|s| s.electrodes).collect();
    (json, readings)
}

/// `p` turned by `deg` degrees about an axis perpendicular to it.
fn turned(p: [f32; 3], deg: f64) -> Vector3<f64> {
    let p = Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64).normalize();
    let helper = if p.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let axis = p.cross(&helper).normalize();
    let t = deg.to_radians();
    p * t.cos() + axis.cross(&p) * t.sin()
}

fn eval(args: &[&str]) -> (bool, Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_handsync-tactile"))
        .arg("eval")
        .args(args)
        .output()
        .expect("runs the binary");
    (
        out.status.success(),
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn eval_prints_the_known_errors_and_draws_the_histogram() {
    let dir = temp_dir("known");
    let (model, readings) = model_and_readings(&dir);
    let loaded = SavedModel::load(&model).unwrap();
    let mut predicted = vec![[0f32; 3]; readings.len()];
    loaded.net.predict_into(&readings, &mut predicted).unwrap();
    let mut csv = header() + "\n";
    for (k, (e, p)) in readings.iter().zip(&predicted).enumerate() {
        let n = turned(*p, (k + 1) as f64);
        let cols: Vec<String> = e.iter().map(|v| v.to_string()).collect();
        csv.push_str(&format!(
            "{},{:.12},{:.12},{:.12}\n",
            cols.join(","),
            n.x,
            n.y,
            n.z
        ));
    }
    let data = dir.join("synthetic_session.csv");
    std::fs::write(&data, csv).unwrap();
    let png = dir.join("hist.png");
    let (ok, _, stdout, stderr) = eval(&[
        "--model",
        model.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ]);
    assert!(ok, "stdout:\n{stdout}\nstderr:\n{stderr}");
    // errors 1..10°: mean 5.5, population sd √8.25 = 2.872, median 5.5, p90 9.1 (linear
    // interpolation at rank 0.9·9 = 8.1), max 10
    let line = stdout
        .lines()
        .find(|l| l.starts_with("angle error:"))
        .unwrap_or_else(|| panic!("no angle error line in\n{stdout}"));
    for want in [
        "mean 5.500°",
        "sd 2.872°",
        "median 5.500°",
        "p90 9.100°",
        "max 10.000°",
        "count 10",
    ] {
        assert!(line.contains(want), "{want:?} not in {line:?}");
    }
    assert!(stdout.contains("SYNTHETIC"), "{stdout}");
    let bytes = std::fs::read(&png).expect("histogram written");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let dir = temp_dir("bad");
    let (model, readings) = model_and_readings(&dir);
    let row = |e: &[f32; 19]| {
        let cols: Vec<String> = e.iter().map(|v| v.to_string()).collect();
        format!("{},0,0,1", cols.join(","))
    };
    let missing = dir.join("no_such.csv");
    let short = dir.join("short_row.csv");
    std::fs::write(
        &short,
        format!("{}\n{}\n0,1,2\n", header(), row(&readings[0])),
    )
    .unwrap();
    let nan = dir.join("nan.csv");
    let mut cols: Vec<String> = row(&readings[1]).split(',').map(String::from).collect();
    cols[4] = "NaN".into();
    std::fs::write(&nan, format!("{}\n{}\n", header(), cols.join(","))).unwrap();
    let cases: [(&Path, &Path, &[&str]); 4] = [
        (&model, &missing, &["no_such.csv"]),
        (&model, &short, &["line 3", "3 columns, expected 22"]),
        (&model, &nan, &["line 2", "column 5", "not finite"]),
        (&missing, &short, &["loading model", "no_such.csv"]),
    ];
    for (m, d, wants) in cases {
        let (ok, code, stdout, stderr) = eval(&[
            "--model",
            m.to_str().unwrap(),
            "--data",
            d.to_str().unwrap(),
        ]);
        assert!(!ok, "{} succeeded: {stdout}", d.display());
        assert_eq!(code, Some(1), "stderr: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        for want in wants {
            assert!(stderr.contains(want), "{want:?} not in {stderr:?}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
