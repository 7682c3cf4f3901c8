//! The MJCF reader rejects what it cannot represent, with an error rather than a panic.

use handsync_hand::{ALLEGRO_LEFT_MJCF, HandError, HandModel};

fn edited(from: &str, to: &str) -> String {
    assert!(
        ALLEGRO_LEFT_MJCF.contains(from),
        "fixture text `{from}` not in the model"
    );
    ALLEGRO_LEFT_MJCF.replacen(from, to, 1)
}

#[test]
fn malformed_xml_is_an_error() {
    assert!(matches!(
        HandModel::from_mjcf_str("<mujoco><worldbody>"),
        Err(HandError::Xml(_))
    ));
}

#[test]
fn missing_palm_is_an_error() {
    let text = edited(r#"<body name="palm""#, r#"<body name="hand""#);
    assert!(matches!(
        HandModel::from_mjcf_str(&text),
        Err(HandError::BodyNotFound(_))
    ));
}

#[test]
fn nan_and_wrong_arity_are_errors() {
    let text = edited(r#"range="-0.47 0.47""#, r#"range="nan 0.47""#);
    assert!(matches!(
        HandModel::from_mjcf_str(&text),
        Err(HandError::BadAttribute { .. })
    ));
    let text = edited(r#"pos="0 0 0.054""#, r#"pos="0 0.054""#);
    assert!(matches!(
        HandModel::from_mjcf_str(&text),
        Err(HandError::BadAttribute { .. })
    ));
}

#[test]
fn unsupported_orientation_is_an_error() {
    let text = edited(
        r#"<body name="ff_medial" pos="0 0 0.054" quat="1 0 0 0""#,
        r#"<body name="ff_medial" pos="0 0 0.054" euler="0 0 0""#,
    );
    assert!(matches!(
        HandModel::from_mjcf_str(&text),
        Err(HandError::Unsupported { .. })
    ));
}

#[test]
fn missing_motor_is_an_error() {
    let text = edited(
        r#"<motor name="tha3" class="allegro" joint="thj3" ctrlrange="-0.7 0.7"/>"#,
        "",
    );
    assert!(
        matches!(HandModel::from_mjcf_str(&text), Err(HandError::NoMotor(name)) if name == "thj3")
    );
}

#[test]
fn degrees_are_converted_like_mujoco_does() {
    let text = edited(
        r#"<compiler angle="radian" autolimits="true"/>"#,
        r#"<compiler autolimits="true"/>"#,
    )
    .replacen(r#"range="-0.47 0.47""#, r#"range="-90 45""#, 1);
    let hand = HandModel::from_mjcf_str(&text).expect("parses");
    let (lo, hi) = hand.joint_limits(handsync_hand::Finger::Index)[0];
    assert!(
        (lo + std::f64::consts::FRAC_PI_2).abs() < 1e-15
            && (hi - std::f64::consts::FRAC_PI_4).abs() < 1e-15
    );
}

#[test]
fn file_loading_reports_io_errors() {
    assert!(matches!(
        HandModel::from_mjcf_file("/nonexistent/allegro.xml"),
        Err(HandError::Io { .. })
    ));
}
