//! A simple scripted squeeze — CONSTANT joint torques, no controller — grasps each object,
//! fingers pointing down (gravity along the palm's +z), and the object stays in the hand (off
//! the floor, not in free fall) for 2 s after the hold is released. Negative control: with zero
//! torque the same object falls. Also: the grasp survives the 90° clockwise wrist turn.

use handsync_sim::{
    GravityPose, ObjectKind, Plant, PlantOptions, QUARTER_TURN_CLOCKWISE, SceneConfig,
};

/// Closing torques (N·m): fingers flex (j1..j3), thumb opposes (j0) and flexes.
const SQUEEZE: [f64; 16] = [
    0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.5, 0.3, 0.3, 0.3,
];

fn grasped(kind: ObjectKind, torque: &[f64; 16]) -> Plant {
    let mut config = SceneConfig::named(kind.name()).expect("scene");
    config.gravity = GravityPose::Z;
    let mut plant = Plant::new(config, PlantOptions::default()).expect("compiles");
    plant.start().expect("starts");
    plant.command(None, torque).expect("valid command");
    plant.advance(0.5).expect("squeeze phase");
    plant.release_object().expect("release");
    plant
}

/// Lowest object height (world z) and largest displacement relative to the palm over `seconds`.
fn watch(plant: &mut Plant, seconds: f64) -> (f64, f64) {
    let start = plant
        .object_state()
        .expect("object")
        .pose_palm
        .translation
        .vector;
    let (mut lowest, mut drift) = (f64::INFINITY, 0.0f64);
    let steps = (seconds / plant.timestep()).round() as usize;
    for _ in 0..steps {
        plant.step().expect("step");
        let o = plant.object_state().expect("object");
        lowest = lowest.min(o.pose_world.translation.z);
        drift = drift.max((o.pose_palm.translation.vector - start).norm());
    }
    (lowest, drift)
}

#[test]
fn constant_torque_squeeze_holds_every_object_for_two_seconds() {
    for kind in ObjectKind::ALL {
        let mut plant = grasped(kind, &SQUEEZE);
        // the grasp first settles (the fingers pull the object towards the palm) ...
        let (lowest_settling, _) = watch(&mut plant, 0.5);
        // ... then holds it
        let (lowest, drift) = watch(&mut plant, 1.5);
        let lowest = lowest.min(lowest_settling);
        println!(
            "{:9} lowest z {lowest:.3} m, drift in palm after settling {:.1} mm",
            kind.name(),
            drift * 1e3
        );
        assert!(lowest > 0.3, "{kind:?} fell: lowest z = {lowest}");
        assert!(drift < 0.02, "{kind:?} slid {drift} m in the hand");
        assert!(
            plant
                .fingertip_contacts()
                .iter()
                .filter(|c| c.is_some())
                .count()
                >= 2,
            "{kind:?} lost contact"
        );
    }
}

#[test]
fn without_torque_every_object_falls() {
    for kind in ObjectKind::ALL {
        let mut plant = grasped(kind, &[0.0; 16]);
        let (lowest, _) = watch(&mut plant, 2.0);
        assert!(
            lowest < 0.1,
            "{kind:?} did not fall without a squeeze: lowest z = {lowest}"
        );
    }
}

#[test]
fn squeezed_cuboid_survives_the_quarter_turn_of_the_wrist() {
    let mut plant = grasped(ObjectKind::Cuboid, &SQUEEZE);
    plant.advance(0.5).expect("settle");
    plant
        .set_wrist_profile(QUARTER_TURN_CLOCKWISE, 1.0)
        .expect("profile");
    let (lowest, drift) = watch(&mut plant, 1.5);
    println!(
        "cuboid during the wrist turn: lowest z {lowest:.3} m, drift {:.1} mm",
        drift * 1e3
    );
    assert!(
        (plant.wrist_angle() - QUARTER_TURN_CLOCKWISE).abs() < 0.02,
        "wrist at {}",
        plant.wrist_angle()
    );
    assert!(
        lowest > 0.3 && drift < 0.03,
        "lowest {lowest}, drift {drift}"
    );
}
