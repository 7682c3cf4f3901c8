//! The demonstration file format: round trip, loader errors naming line and field, resampling,
//! the object frame and ψ.

use std::path::PathBuf;

use handsync_segmenter::{
    CONTRIBUTING, Demonstration, ObservationSettings, PSI_DIM, SegmenterError, SyntheticGaiting,
    THUMB_UPDATING, process_demonstration,
};

fn scratch(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("handsync-segmenter-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn short_demo() -> Demonstration {
    SyntheticGaiting {
        seed: 5,
        cycles: 1,
        ..Default::default()
    }
    .generate("demo")
}

#[test]
fn synthetic_demonstrations_round_trip_through_the_files() {
    let dir = scratch("roundtrip");
    let demo = short_demo();
    demo.write(&dir).unwrap();
    let back = Demonstration::load(&dir, "demo").unwrap();
    assert_eq!(back.mocap.len(), demo.mocap.len());
    assert_eq!(back.pressure.len(), demo.pressure.len());
    assert!(back.has_labels());
    for (a, b) in back.mocap.iter().zip(&demo.mocap) {
        assert_eq!(a.label, b.label);
        assert!((a.t - b.t).abs() < 1e-6);
        for f in 0..4 {
            for k in 0..3 {
                assert!((a.fingertips[f][k] - b.fingertips[f][k]).abs() < 1e-6);
            }
        }
    }
    let all = Demonstration::load_dir(&dir).unwrap();
    assert_eq!(all.len(), 1);
    assert_eq!(all[0].name, "demo");
}

fn write_pair(dir: &std::path::Path, mocap: &str, pressure: &str) {
    std::fs::write(dir.join("bad.mocap.csv"), mocap).unwrap();
    std::fs::write(dir.join("bad.pressure.csv"), pressure).unwrap();
}

const HEADER: &str = "t,obj_x,obj_y,obj_z,obj_qw,obj_qx,obj_qy,obj_qz,thumb_x,thumb_y,thumb_z,index_x,index_y,index_z,middle_x,middle_y,middle_z,ring_x,ring_y,ring_z";
const ROW0: &str = "0.000,0,0,0.1,1,0,0,0,0,-0.03,0.1,0,0.03,0.1,-0.01,0.03,0.1,-0.02,0,0.07";
const ROW1: &str = "0.004,0,0,0.1,1,0,0,0,0,-0.03,0.1,0,0.03,0.1,-0.01,0.03,0.1,-0.02,0,0.07";
const PRESSURE: &str = "t,thumb,index,middle,ring\n0.0,1,1,1,1\n0.02,1,1,1,1\n";

fn parse_error(mocap: &str, pressure: &str) -> (u64, String, String) {
    let dir = scratch("errors");
    write_pair(&dir, mocap, pressure);
    match Demonstration::load(&dir, "bad") {
        Err(SegmenterError::Parse {
            line,
            field,
            reason,
            ..
        }) => (line, field, reason),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn loader_errors_name_the_line_and_the_field() {
    let (line, field, reason) = parse_error("t,obj_x\n0,0\n", PRESSURE);
    assert_eq!((line, field.as_str()), (1, "obj_y"));
    assert!(reason.contains("missing column"));

    let bad = ROW1.replacen("0.03", "abc", 1);
    let (line, field, reason) = parse_error(&format!("{HEADER}\n{ROW0}\n{bad}\n"), PRESSURE);
    assert_eq!((line, field.as_str()), (3, "thumb_y"), "{reason}");

    let nan = ROW1.replacen("0.1", "NaN", 1);
    let (line, field, _) = parse_error(&format!("{HEADER}\n{ROW0}\n{nan}\n"), PRESSURE);
    assert_eq!((line, field.as_str()), (3, "obj_z"));

    let (line, field, _) = parse_error(&format!("{HEADER}\n{ROW1}\n{ROW0}\n"), PRESSURE);
    assert_eq!((line, field.as_str()), (3, "t"));

    let q = ROW1.replacen(",1,0,0,0,", ",0.5,0,0,0,", 1);
    let (line, field, _) = parse_error(&format!("{HEADER}\n{ROW0}\n{q}\n"), PRESSURE);
    assert_eq!((line, field.as_str()), (3, "obj_qw"));

    let (line, field, _) = parse_error(&format!("{HEADER},label\n{ROW0},0\n{ROW1},x\n"), PRESSURE);
    assert_eq!((line, field.as_str()), (3, "label"));

    let (line, field, _) = parse_error(
        &format!("{HEADER}\n{ROW0}\n{ROW1}\n"),
        "t,thumb,index,middle\n0,1,1,1\n",
    );
    assert_eq!((line, field.as_str()), (1, "ring"));

    // Comment lines are allowed and do not shift the reported line numbers' meaning.
    let (line, _, _) = parse_error(&format!("{HEADER}\n# note\n{ROW0}\n{ROW0}\n"), PRESSURE);
    assert_eq!(line, 4);
}

#[test]
fn structural_problems_are_reported() {
    let dir = scratch("structure");
    assert!(matches!(
        Demonstration::load(&dir, "missing"),
        Err(SegmenterError::Io { .. })
    ));
    write_pair(&dir, &format!("{HEADER}\n{ROW0}\n"), PRESSURE);
    assert!(matches!(
        Demonstration::load(&dir, "bad"),
        Err(SegmenterError::Demonstration { .. })
    ));
    // Streams that do not overlap in time.
    write_pair(
        &dir,
        &format!("{HEADER}\n{ROW0}\n{ROW1}\n"),
        "t,thumb,index,middle,ring\n5.0,1,1,1,1\n5.02,1,1,1,1\n",
    );
    let demo = Demonstration::load(&dir, "bad").unwrap();
    let e = process_demonstration(&demo, &ObservationSettings::default()).unwrap_err();
    assert!(e.to_string().contains("do not overlap"), "{e}");
    let empty = scratch("empty");
    assert!(Demonstration::load_dir(&empty).is_err());
}

#[test]
fn observations_are_in_the_object_frame_on_one_clock() {
    let demo = short_demo();
    let settings = ObservationSettings {
        rate_hz: 100.0,
        velocity_window_s: 0.06,
    };
    let p = process_demonstration(&demo, &settings).unwrap();
    // One clock at 100 Hz over the overlap of both streams.
    assert!(
        p.times
            .windows(2)
            .all(|w| ((w[1] - w[0]) - 0.01).abs() < 1e-9)
    );
    assert!(p.times[0] >= demo.pressure[0].t);
    let psi = p.psi();
    assert_eq!(psi.len(), p.len() * PSI_DIM);
    assert!(psi.iter().all(|v| v.is_finite()));
    let labels = p.labels.clone().unwrap();
    // While contributing, the object rolls: fingertips move in the world but not relative to
    // the object, so their object-frame speed and relative angular velocity stay small.
    let mid: Vec<usize> = (0..p.len())
        .filter(|&t| {
            labels[t] == CONTRIBUTING
                && t > 10
                && labels[t - 10] == CONTRIBUTING
                && labels.get(t + 10) == Some(&CONTRIBUTING)
        })
        .collect();
    assert!(!mid.is_empty());
    let roll: f64 = mid.iter().map(|&t| p.object_twist[t][3].abs()).sum::<f64>() / mid.len() as f64;
    assert!(
        roll > 0.2,
        "object angular speed while contributing: {roll}"
    );
    for f in 0..4 {
        let mean_w: f64 = mid
            .iter()
            .map(|&t| {
                p.angular_velocities[t][f]
                    .iter()
                    .map(|v| v * v)
                    .sum::<f64>()
                    .sqrt()
            })
            .sum::<f64>()
            / mid.len() as f64;
        assert!(
            mean_w < 0.3,
            "finger {f}: mean relative angular speed {mean_w}"
        );
    }
    let (a, b) = (mid[0], mid[mid.len() - 1]);
    let dist = |x: [f64; 3], y: [f64; 3]| {
        ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
    };
    assert!(dist(p.positions[a][0], p.positions[b][0]) < 0.002);
    let world = |t: f64| {
        demo.mocap
            .iter()
            .min_by(|x, y| (x.t - t).abs().total_cmp(&(y.t - t).abs()))
            .unwrap()
            .fingertips[0]
    };
    assert!(dist(world(p.times[a]), world(p.times[b])) > 0.005);
    // While the thumb updates, its relative angular velocity is large and its pressure low.
    let upd: Vec<usize> = (0..p.len())
        .filter(|&t| labels[t] == THUMB_UPDATING)
        .collect();
    let w_thumb: f64 = upd
        .iter()
        .map(|&t| {
            p.angular_velocities[t][0]
                .iter()
                .map(|v| v * v)
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    assert!(w_thumb > 0.5, "peak thumb relative angular speed {w_thumb}");
    let p_thumb: f64 = upd.iter().map(|&t| p.pressures[t][0]).sum::<f64>() / upd.len() as f64;
    assert!(
        p_thumb < 3.0,
        "mean thumb pressure while updating {p_thumb}"
    );
}
