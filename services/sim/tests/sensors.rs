//! Sensor outputs: synthetic BioTac frames at 60 Hz that respond to contact, ground-truth
//! contacts consistent with MuJoCo, and the object pose in the palm frame.

use handsync_hand::Finger;
use handsync_sim::{GravityPose, ObjectKind, Plant, PlantOptions, SceneConfig, TACTILE_RATE_HZ};

const SQUEEZE: [f64; 16] = [
    0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.5, 0.3, 0.3, 0.3,
];

#[test]
fn tactile_frames_come_at_60_hz_and_respond_to_contact() {
    let mut config = SceneConfig::named("baseball").expect("scene");
    config.gravity = GravityPose::Z;
    let mut p = Plant::new(
        config,
        PlantOptions {
            seed: 3,
            ..PlantOptions::default()
        },
    )
    .expect("compiles");
    p.start().expect("start");
    let mut frames = 0;
    let mut free = None;
    for _ in 0..1000 {
        p.step().expect("step");
        if let Some(f) = p.take_tactile() {
            frames += 1;
            assert!(f.iter().all(|t| t.synthetic));
            if free.is_none() {
                free = Some(f);
            }
        }
    }
    assert_eq!(
        frames, TACTILE_RATE_HZ as usize,
        "one second gives 60 frames"
    );
    p.command(None, &SQUEEZE).expect("command");
    p.advance(0.5).expect("squeeze");
    let pressed = loop {
        p.step().expect("step");
        if let Some(f) = p.take_tactile() {
            break f;
        }
    };
    let free = free.expect("frames");
    for finger in Finger::ALL {
        let i = finger.index();
        let contact = p.fingertip_contacts()[i];
        let delta = pressed[i].reading.pressure - free[i].reading.pressure;
        if contact.is_some_and(|c| c.normal_force > 0.5) {
            assert!(
                delta > 50.0,
                "{finger:?} pressed but pressure rose only {delta}"
            );
        }
    }
    assert!(
        p.fingertip_contacts()
            .iter()
            .filter(|c| c.is_some_and(|c| c.normal_force > 0.5))
            .count()
            >= 2
    );
}

#[test]
fn contacts_point_out_of_the_fingertip_and_the_object_pose_is_in_the_palm() {
    let mut config = SceneConfig::named(ObjectKind::Cuboid.name()).expect("scene");
    config.gravity = GravityPose::Z;
    let mut p = Plant::new(config, PlantOptions::default()).expect("compiles");
    p.start().expect("start");
    let start = p.object_state().expect("object").pose_palm;
    let expected = handsync_sim::default_object_pose(ObjectKind::Cuboid);
    assert!((start.translation.vector - expected.translation.vector).norm() < 1e-9);
    p.command(None, &SQUEEZE).expect("command");
    p.advance(0.5).expect("squeeze");
    let palm = p.fingertip_contacts_in_palm();
    let hand = p.hand_model().clone();
    let q = p.joint_state().q;
    for finger in Finger::ALL {
        let Some(c) = palm[finger.index()] else {
            continue;
        };
        let qf = handsync_hand::HandModel::finger_joints(&q, finger);
        let tip = hand.fingertip_pose(finger, &qf);
        let cap = hand.fingertip_capsule(finger);
        let centre = tip.transform_point(&cap.center.into()).coords;
        // the normal points away from the capsule towards the contact point's outside
        assert!(
            c.normal.dot(&(c.point - centre)) > 0.0,
            "{finger:?}: normal points into the fingertip"
        );
        assert!(
            c.force.dot(&c.normal) > 0.0,
            "{finger:?}: the fingertip pushes the object"
        );
        assert!((c.point - centre).norm() < cap.half_length + cap.radius + 0.01);
    }
}

/// While the wrist turns, the object's twist relative to the palm (palm coordinates) matches
/// the finite difference of its palm-frame pose.
#[test]
fn object_twist_in_the_palm_matches_the_pose_derivative_while_the_wrist_turns() {
    let mut config = SceneConfig::named(ObjectKind::Cuboid.name()).expect("scene");
    config.gravity = GravityPose::Y;
    let mut p = Plant::new(config, PlantOptions::default()).expect("compiles");
    p.start().expect("start");
    // A 2 s quarter turn; checked around mid-profile (ω ≈ 1.5 rad/s), where the finite
    // difference's own error (~ ω²·r·dt) stays well under the tolerance.
    p.set_wrist_profile(handsync_sim::QUARTER_TURN_CLOCKWISE, 2.0)
        .expect("profile");
    p.advance(1.0).expect("turning");
    let dt = p.timestep();
    let mut checked = 0;
    for _ in 0..50 {
        let a = p.object_state().expect("object").pose_palm;
        p.step().expect("step");
        let b = p.object_state().expect("object").pose_palm;
        let (vb, wb) = p.object_twist_in_palm().expect("object");
        let v_fd = (b.translation.vector - a.translation.vector) / dt;
        let w_fd = (b.rotation * a.rotation.inverse()).scaled_axis() / dt;
        // MuJoCo integrates positions with the step's new velocities (semi-implicit), so the
        // difference over the step matches the twist after it.
        let (v, w) = (vb, wb);
        assert!(
            w.norm() > 0.5,
            "the palm turns, so the object turns relative to it: {w:?}"
        );
        assert!(
            (v - v_fd).norm() < 1e-3 * (1.0 + v.norm()),
            "{v:?} vs {v_fd:?}"
        );
        assert!(
            (w - w_fd).norm() < 1e-3 * (1.0 + w.norm()),
            "{w:?} vs {w_fd:?}"
        );
        checked += 1;
    }
    assert_eq!(checked, 50);
}
