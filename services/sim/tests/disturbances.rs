//! Disturbances (Fig 6, Fig 18): block a finger, push the object, pull a finger, hang a
//! pendulum, shift the internal mass; and their validation.

use handsync_hand::Finger;
use handsync_sim::{
    Disturbance, GravityPose, ObjectKind, Plant, PlantOptions, SceneConfig, SimError,
};
use mujoco_rs::mujoco_c::_mjtObjBase::mjOBJ_JOINT;
use nalgebra::Vector3;

const SQUEEZE: [f64; 16] = [
    0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.5, 0.3, 0.3, 0.3,
];

fn started(name: &str, gravity: GravityPose) -> Plant {
    let mut config = SceneConfig::named(name).expect("scene");
    config.gravity = gravity;
    let mut p = Plant::new(config, PlantOptions::default()).expect("compiles");
    p.start().expect("start");
    p
}

fn grasped(kind: ObjectKind) -> Plant {
    let mut p = started(kind.name(), GravityPose::Z);
    p.command(None, &SQUEEZE).expect("command");
    p.advance(0.5).expect("squeeze");
    p.release_object().expect("release");
    p.advance(0.5).expect("settle");
    p
}

#[test]
fn a_blocked_finger_does_not_move_until_the_block_ends() {
    let mut p = started("hand", GravityPose::X);
    p.disturb(Disturbance::BlockFinger {
        finger: Finger::Index,
        duration_s: 0.3,
    })
    .expect("block");
    let q0 = p.joint_state().q;
    let mut tau = [0.0; 16];
    tau[..8].copy_from_slice(&[0.0, 0.5, 0.5, 0.5, 0.0, 0.5, 0.5, 0.5]);
    p.command(None, &tau).expect("command");
    p.advance(0.25).expect("blocked phase");
    let q = p.joint_state().q;
    for j in 0..4 {
        assert!(
            (q[j] - q0[j]).abs() < 0.02,
            "blocked ffj{j} moved {} rad",
            q[j] - q0[j]
        );
    }
    assert!(q[5] > q0[5] + 0.3, "the free middle finger moves");
    p.advance(0.3).expect("after the block");
    assert!(
        p.joint_state().q[1] > q0[1] + 0.3,
        "index moves once unblocked"
    );
}

#[test]
fn pushing_the_object_moves_it_and_pulling_a_finger_moves_the_finger() {
    let mut p = started("cuboid", GravityPose::Z);
    p.release_object().expect("release");
    p.step().expect("step");
    let v0 = p.object_state().expect("object").linear_velocity;
    p.disturb(Disturbance::PushObject {
        force: Vector3::new(2.0, 0.0, 0.0),
        duration_s: 0.05,
    })
    .expect("push");
    p.advance(0.05).expect("push");
    let v = p.object_state().expect("object").linear_velocity;
    assert!(
        v.x - v0.x > 0.5,
        "push of 2 N for 50 ms on 0.1 kg: Δvx = {}",
        v.x - v0.x
    );

    let mut p = started("hand", GravityPose::X);
    let before = p.fingertip_pose_mujoco(Finger::Thumb).translation.vector;
    let palm = p.palm_pose();
    let away = palm.rotation * Vector3::new(0.0, -1.0, 0.0);
    p.disturb(Disturbance::PullFinger {
        finger: Finger::Thumb,
        force: away * 3.0,
        duration_s: 0.2,
    })
    .expect("pull");
    p.advance(0.2).expect("pull");
    p.step().expect("one more for the kinematics");
    let after = p.fingertip_pose_mujoco(Finger::Thumb).translation.vector;
    assert!(
        (after - before).y < -0.005,
        "thumb tip pulled along palm −y: {:?}",
        after - before
    );
}

#[test]
fn a_hung_pendulum_hangs_from_the_grasped_object() {
    let mut p = grasped(ObjectKind::Cuboid);
    p.disturb(Disturbance::HangPendulum { mass_fraction: 0.2 })
        .expect("hang");
    p.advance(1.0).expect("hanging");
    let o = p.object_state().expect("object");
    assert!(o.pose_world.translation.z > 0.3, "still held");
    // the pendulum bob hangs 0.1 m below the object centre
    let data = p.mujoco();
    let pend = data
        .model()
        .name_to_id(mujoco_rs::mujoco_c::_mjtObjBase::mjOBJ_BODY, "pendulum")
        .expect("pendulum");
    let bob = data.xpos()[pend];
    let below = o.pose_world.translation.z - bob[2];
    assert!((below - 0.1).abs() < 0.02, "bob {below} m below the object");
    assert!(
        (data.model().body_mass()[pend] - 0.02).abs() < 1e-12,
        "20 % of 0.1 kg"
    );
    p.clear_disturbances().expect("clear");
    p.advance(0.1).expect("after clearing");
}

#[test]
fn shifting_the_internal_mass_moves_rice_and_water_and_is_refused_without_one() {
    for kind in [ObjectKind::Tumbler, ObjectKind::Glass] {
        let mut p = started(kind.name(), GravityPose::Z);
        let model = p.mujoco().model();
        let jx = model
            .name_to_id(mjOBJ_JOINT, "internal_y")
            .expect("internal joint");
        let adr = model.jnt_qposadr()[jx] as usize;
        let before = p.mujoco().qpos()[adr];
        p.disturb(Disturbance::ShiftMass {
            displacement: Vector3::new(0.005, 0.008, 0.0),
        })
        .expect("shift");
        let after = p.mujoco().qpos()[adr];
        assert!(
            (after - before).abs() > 1e-3,
            "{kind:?}: internal_y {before} → {after}"
        );
    }
    let mut p = started("cuboid", GravityPose::Z);
    assert!(matches!(
        p.disturb(Disturbance::ShiftMass {
            displacement: Vector3::x() * 0.01
        }),
        Err(SimError::Disturbance(_))
    ));
    let mut p = started("hand", GravityPose::Z);
    assert!(
        p.disturb(Disturbance::HangPendulum { mass_fraction: 0.2 })
            .is_err()
    );
    assert!(
        p.disturb(Disturbance::HangPendulum { mass_fraction: 1.5 })
            .is_err()
    );
    assert!(
        p.disturb(Disturbance::BlockFinger {
            finger: Finger::Ring,
            duration_s: f64::NAN
        })
        .is_err()
    );
}

#[test]
fn tumbler_rice_slides_to_the_low_side_when_the_tumbler_lies_down_and_stays_when_upright() {
    // Held tumbler, fingers-down pose: the default pose lays its axis horizontal.
    let mut lying = started("tumbler", GravityPose::Z);
    lying.advance(1.0).expect("settle");
    let mut config = SceneConfig::named("tumbler").expect("scene");
    config.gravity = GravityPose::Z;
    let mut upright_pose = handsync_sim::default_object_pose(ObjectKind::Tumbler);
    // object z along the palm's −z = world up in this pose; clear of the fingers
    upright_pose.rotation =
        nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    upright_pose.translation.vector.x = 0.14;
    config.object_pose_in_palm = Some(upright_pose);
    let mut upright = Plant::new(config, PlantOptions::default()).expect("compiles");
    upright.start().expect("start");
    upright.advance(1.0).expect("settle");
    let offset = |p: &Plant| {
        let m = p.mujoco().model();
        ["internal_x", "internal_y", "internal_z"].map(|n| {
            let j = m.name_to_id(mjOBJ_JOINT, n).expect("joint");
            p.mujoco().qpos()[m.jnt_qposadr()[j] as usize]
        })
    };
    let (l, u) = (offset(&lying), offset(&upright));
    println!("rice offset from its upright rest (m): lying {l:.4?}, upright {u:.4?}");
    let lateral = |o: [f64; 3]| (o[0] * o[0] + o[1] * o[1]).sqrt();
    assert!(
        lateral(l) > 0.010,
        "rice did not slide sideways in the lying tumbler: {l:?}"
    );
    assert!(
        lateral(u) < 1e-3 && u[2].abs() < 1e-3,
        "rice moved in the upright tumbler: {u:?}"
    );
}

/// The magnitude cap (issue 17, item 3): a 1e30 N push or pull is rejected with a reason and
/// the plant steps on; a push or pull AT the cap, in every direction, on the object and on
/// every fingertip, runs for half a second without MuJoCo diverging.
#[test]
fn absurd_forces_are_rejected_and_forces_at_the_cap_do_not_diverge() {
    let mut p = started("cuboid", GravityPose::Z);
    p.release_object().expect("release");
    for (name, d) in [
        (
            "push",
            Disturbance::PushObject {
                force: Vector3::new(1e30, 0.0, 0.0),
                duration_s: 1.0,
            },
        ),
        (
            "pull",
            Disturbance::PullFinger {
                finger: Finger::Index,
                force: Vector3::new(0.0, 0.0, -1e30),
                duration_s: 1.0,
            },
        ),
    ] {
        let e = p.disturb(d).expect_err(name).to_string();
        assert!(e.contains("limit"), "{name}: {e}");
    }
    p.advance(0.1).expect("the plant steps on");
    let cap = handsync_sim::MAX_DISTURBANCE_FORCE_N;
    for axis in [
        Vector3::x(),
        -Vector3::x(),
        Vector3::y(),
        -Vector3::y(),
        Vector3::z(),
        -Vector3::z(),
    ] {
        let mut p = started("cuboid", GravityPose::Z);
        p.release_object().expect("release");
        p.disturb(Disturbance::PushObject {
            force: axis * cap,
            duration_s: 0.5,
        })
        .expect("push at the cap");
        for finger in Finger::ALL {
            p.disturb(Disturbance::PullFinger {
                finger,
                force: axis * cap,
                duration_s: 0.5,
            })
            .expect("pull at the cap");
        }
        p.advance(0.5)
            .unwrap_or_else(|e| panic!("{cap} N along {axis:?}: {e}"));
    }
}
