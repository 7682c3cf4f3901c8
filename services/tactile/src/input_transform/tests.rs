//! The transforms: scale invariance, the log-norm's shift, rejection of readings without a
//! direction, and the CPU path (inference) agreeing with the tensor path (training).

use super::*;

fn reading(seed: u32) -> [f32; ELECTRODE_COUNT] {
    // a deterministic, varied reading with both signs, as the centred recording has
    std::array::from_fn(|i| ((i as f32 + 1.0) * (seed as f32 + 0.7)).sin() * 120.0 + i as f32)
}

fn features(t: InputTransform, rho: &[f32; ELECTRODE_COUNT]) -> Vec<f32> {
    let mut out = vec![0f32; t.features()];
    t.apply(rho, &mut out).unwrap();
    out
}

#[test]
fn dividing_transforms_ignore_the_press_strength() {
    let rho = reading(3);
    for t in [
        InputTransform::L2,
        InputTransform::L1,
        InputTransform::MeanResidualL2,
        InputTransform::L2LogNorm,
        InputTransform::L1LogNorm,
    ] {
        let a = features(t, &rho);
        for gain in [0.01f32, 0.5, 3.0, 250.0] {
            let b = features(t, &rho.map(|v| v * gain));
            for i in 0..ELECTRODE_COUNT {
                assert!(
                    (a[i] - b[i]).abs() < 1e-5,
                    "{t} ×{gain}: {} vs {}",
                    a[i],
                    b[i]
                );
            }
            if t.features() > ELECTRODE_COUNT {
                // the log-norm moves by ln(gain), and only it
                let shift = b[ELECTRODE_COUNT] - a[ELECTRODE_COUNT];
                assert!((shift - gain.ln()).abs() < 1e-4, "{t} ×{gain}: {shift}");
            }
        }
    }
}

#[test]
fn unit_norms_and_residual_mean() {
    let rho = reading(5);
    let l2 = features(InputTransform::L2, &rho);
    assert!((l2.iter().map(|v| v * v).sum::<f32>() - 1.0).abs() < 1e-5);
    let l1 = features(InputTransform::L1, &rho);
    assert!((l1.iter().map(|v| v.abs()).sum::<f32>() - 1.0).abs() < 1e-5);
    let r = features(InputTransform::MeanResidual, &rho);
    assert!(r.iter().sum::<f32>().abs() < 1e-3);
    // a common offset is removed by the residual
    let shifted = features(InputTransform::MeanResidual, &rho.map(|v| v + 40.0));
    for (a, b) in r.iter().zip(&shifted) {
        assert!((a - b).abs() < 1e-3);
    }
    assert_eq!(features(InputTransform::Raw, &rho), rho.to_vec());
}

#[test]
fn a_reading_without_direction_is_an_error_not_a_panic() {
    let zero = [0f32; ELECTRODE_COUNT];
    for t in [
        InputTransform::L2,
        InputTransform::L2LogNorm,
        InputTransform::L1,
        InputTransform::L1LogNorm,
        InputTransform::MeanResidualL2,
    ] {
        let mut out = vec![0f32; t.features()];
        let msg = t.apply(&zero, &mut out).unwrap_err().to_string();
        assert!(
            msg.contains("norm") && msg.contains("no direction"),
            "{t}: {msg}"
        );
    }
    // all electrodes equal: no direction once the common mode is removed
    let flat = [7f32; ELECTRODE_COUNT];
    let mut out = vec![0f32; ELECTRODE_COUNT];
    assert!(
        InputTransform::MeanResidualL2
            .apply(&flat, &mut out)
            .is_err()
    );
    // the undivided transforms accept a zero reading
    assert!(InputTransform::Raw.apply(&zero, &mut out).is_ok());
    assert!(InputTransform::MeanResidual.apply(&zero, &mut out).is_ok());
}

#[test]
fn non_finite_readings_are_errors_for_every_transform() {
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut rho = reading(1);
        rho[4] = bad;
        for t in InputTransform::ALL {
            let mut out = vec![0f32; t.features()];
            let msg = t.apply(&rho, &mut out).unwrap_err().to_string();
            assert!(
                msg.contains("electrode 4") && msg.contains("not finite"),
                "{msg}"
            );
        }
    }
    // a batch names the row
    let rows = [reading(1), [0f32; ELECTRODE_COUNT]];
    let msg = InputTransform::L2
        .apply_rows(&rows)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("input row 1"), "{msg}");
    // a wrong output length is an error too
    let mut short = vec![0f32; 3];
    assert!(InputTransform::L2.apply(&reading(1), &mut short).is_err());
}

#[test]
fn cpu_and_tensor_paths_agree() {
    let rows: Vec<[f32; ELECTRODE_COUNT]> = (0..6).map(reading).collect();
    let xs = crate::network::input_tensor(&rows);
    for t in InputTransform::ALL {
        let cpu = t.apply_rows(&rows).unwrap();
        let y = t.apply_tensor(&xs);
        assert_eq!(y.size(), [rows.len() as i64, t.features() as i64], "{t}");
        let mut gpu = vec![0f32; cpu.len()];
        y.contiguous().copy_data(&mut gpu, cpu.len());
        for (a, b) in cpu.iter().zip(&gpu) {
            assert!((a - b).abs() <= 1e-4 * a.abs().max(1.0), "{t}: {a} vs {b}");
        }
    }
}

#[test]
fn names_round_trip() {
    for t in InputTransform::ALL {
        assert_eq!(t.name().parse::<InputTransform>().unwrap(), t);
        let json = serde_json::to_string(&t).unwrap();
        assert_eq!(json, format!("\"{}\"", t.name()));
        assert_eq!(serde_json::from_str::<InputTransform>(&json).unwrap(), t);
    }
    let msg = "l3".parse::<InputTransform>().unwrap_err().to_string();
    assert!(msg.contains("l2-log-norm"), "{msg}");
}
