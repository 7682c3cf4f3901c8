//! Data loading: the shared BioTac recording, bad rows reported by line, the raw quaternion form.

use handsync_tactile::dataset::{normal_from_quaternions, parse_csv};
use handsync_tactile::{LoadOptions, TactileError};

/// The shared BioTac recording: `$HANDSYNC_SHARED_DIR/data/biotac/trial1.csv`, by default
/// `<repo>/../shared/data/biotac/trial1.csv`.
fn default_biotac_csv() -> std::path::PathBuf {
    std::env::var_os("HANDSYNC_SHARED_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared"))
        .join("data/biotac/trial1.csv")
}

fn header_normal() -> String {
    let mut h: Vec<String> = (1..=19).map(|i| format!("e{i}")).collect();
    h.extend(["nx", "ny", "nz"].map(String::from));
    h.join(",")
}

fn row(e: f64, n: [f64; 3]) -> String {
    let mut v: Vec<String> = (0..19).map(|i| format!("{}", e + i as f64)).collect();
    v.extend(n.iter().map(|x| x.to_string()));
    v.join(",")
}

#[test]
fn shared_biotac_trial_loads_with_unit_normals() {
    let path = default_biotac_csv();
    if !path.is_file() {
        // The recording lives beside the repository (../shared/data/biotac/trial1.csv), not in
        // it; CI sets HANDSYNC_REQUIRE_SHARED_DATA=1, where its absence is a failure.
        let msg = format!(
            "{} missing: set HANDSYNC_SHARED_DIR to the folder holding data/biotac/ (the project's shared data folder)",
            path.display()
        );
        assert!(
            std::env::var_os("HANDSYNC_REQUIRE_SHARED_DATA").is_none(),
            "{msg}"
        );
        eprintln!("SKIPPED: {msg}");
        return;
    }
    let data = handsync_tactile::dataset::load_csv(&path, LoadOptions::default()).unwrap();
    assert_eq!(data.len(), 4030);
    assert!(!data.synthetic);
    assert!(data.skipped.is_empty());
    assert_eq!(data.sha256.len(), 64);
    for s in &data.samples {
        let n = s.normal.iter().map(|v| v * v).sum::<f32>().sqrt();
        assert!((n - 1.0).abs() < 1e-5);
    }
}

#[test]
fn bad_rows_are_reported_by_line_number() {
    let text = [
        header_normal(),
        row(1.0, [0.0, 0.0, 1.0]),                       // line 2 ok
        row(1.0, [0.0, 0.0, 1.0]).replace("1,", "NaN,"), // line 3 NaN
        "1,2,3".to_string(),                             // line 4 wrong width
        row(1.0, [0.0, 0.5, 0.5]),                       // line 5 non-unit
        row(2.0, [1.0, 0.0, 0.0]),                       // line 6 ok
        row(1.0, [0.0, 0.0, 1.0]).replace("1,", "x,"),   // line 7 not a number
    ]
    .join("\n");
    let err = parse_csv(text.as_bytes(), "t.csv", LoadOptions::default()).unwrap_err();
    let TactileError::BadRows { rows, .. } = &err else {
        panic!("expected BadRows, got {err}");
    };
    let lines: Vec<u64> = rows.iter().map(|r| r.line).collect();
    assert_eq!(lines, vec![3, 4, 5, 7], "{err}");
    let msg = err.to_string();
    assert!(
        msg.contains("line 3") && msg.contains("not finite"),
        "{msg}"
    );
    assert!(msg.contains("line 4") && msg.contains("3 columns"), "{msg}");
    assert!(msg.contains("line 5") && msg.contains("length"), "{msg}");

    let opt_in = LoadOptions {
        skip_bad_rows: true,
        ..Default::default()
    };
    let data = parse_csv(text.as_bytes(), "t.csv", opt_in).unwrap();
    assert_eq!(data.len(), 2);
    assert_eq!(data.skipped.len(), 4);
    assert_eq!(data.samples[1].normal, [1.0, 0.0, 0.0]);
    assert_eq!(data.samples[1].electrodes[3], 5.0);
}

#[test]
fn unknown_header_is_an_error() {
    let text = "a,b,c\n1,2,3\n";
    let err = parse_csv(text.as_bytes(), "h.csv", LoadOptions::default()).unwrap_err();
    assert!(matches!(err, TactileError::Header { .. }), "{err}");
}

#[test]
fn raw_quaternion_form_gives_appendix_c_normals() {
    let mut h: Vec<String> = (1..=19).map(|i| format!("e{i}")).collect();
    h.extend(
        [
            "qf_w", "qf_x", "qf_y", "qf_z", "qc_w", "qc_x", "qc_y", "qc_z",
        ]
        .map(String::from),
    );
    let qf = [0.9, 0.1, -0.3, 0.2];
    let qc = [0.7, 0.0, 0.7, 0.1];
    let mut r: Vec<String> = (0..19).map(|i| i.to_string()).collect();
    r.extend(qf.iter().chain(&qc).map(|x| x.to_string()));
    let text = format!("{}\n{}\n{}\n", h.join(","), r.join(","), {
        // a zero quaternion: reported, not skipped
        let mut z: Vec<String> = (0..19).map(|i| i.to_string()).collect();
        z.extend(["0", "0", "0", "0", "1", "0", "0", "0"].map(String::from));
        z.join(",")
    });
    let err = parse_csv(text.as_bytes(), "raw.csv", LoadOptions::default()).unwrap_err();
    assert!(err.to_string().contains("line 3"), "{err}");
    let data = parse_csv(
        text.as_bytes(),
        "raw.csv",
        LoadOptions {
            skip_bad_rows: true,
            ..Default::default()
        },
    )
    .unwrap();
    let expected = normal_from_quaternions(qf, qc).unwrap();
    let n = data.samples[0].normal;
    assert!((n[0] as f64 - expected.x).abs() < 1e-6);
    assert!((n[1] as f64 - expected.y).abs() < 1e-6);
    assert!((n[2] as f64 - expected.z).abs() < 1e-6);
}
