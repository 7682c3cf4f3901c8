//! Every scene loads and settles under gravity for 1 s without blowing up, in the three
//! gravity poses of Fig 9; the mass properties MuJoCo simulates are the documented ones.

use handsync_sim::{GravityPose, ObjectKind, Plant, PlantOptions, SceneConfig};
use mujoco_rs::mujoco_c::_mjtObjBase::mjOBJ_BODY;

const NAMES: [&str; 6] = ["hand", "cuboid", "baseball", "tumbler", "ring", "glass"];

fn plant(name: &str, gravity: GravityPose, hold: bool) -> Plant {
    let mut config = SceneConfig::named(name).expect("known scene");
    config.gravity = gravity;
    config.hold_object = hold && config.object.is_some();
    let mut plant = Plant::new(config, PlantOptions::default()).expect("scene compiles");
    plant.start().expect("starts");
    plant
}

#[test]
fn every_scene_settles_for_one_second_in_each_gravity_pose() {
    for name in NAMES {
        for gravity in [GravityPose::X, GravityPose::Y, GravityPose::Z] {
            let mut p = plant(name, gravity, true);
            p.advance(1.0)
                .unwrap_or_else(|e| panic!("{name} {gravity:?}: {e}"));
            let js = p.joint_state();
            assert!(js.q.iter().chain(js.qd.iter()).all(|x| x.is_finite()));
            // Unpowered fingers sag under gravity, slowed by the 0.1 N·m·s/rad joint damping
            // (a viscous fall, ~0.4 rad/s at most): bounded, never a blow-up.
            assert!(
                js.qd.amax() < 1.0,
                "{name} {gravity:?}: |qd| = {}",
                js.qd.amax()
            );
            let hand = p.hand_model();
            for f in handsync_hand::Finger::ALL {
                for (j, (lo, hi)) in hand.joint_limits(f).iter().enumerate() {
                    let q = js.q[4 * f.index() + j];
                    assert!(
                        q > lo - 0.05 && q < hi + 0.05,
                        "{name} {gravity:?}: {f:?} joint {j} at {q}"
                    );
                }
            }
            assert!(
                p.wrist_angle().abs() < 1e-3,
                "{name} {gravity:?}: wrist drifted to {}",
                p.wrist_angle()
            );
            if let Some(o) = p.object_state() {
                assert!(
                    o.linear_velocity.norm() < 0.01,
                    "{name} {gravity:?}: held object moving at {} m/s",
                    o.linear_velocity.norm()
                );
            }
            assert!((p.time() - 1.0).abs() < 1e-9);
        }
    }
}

#[test]
fn released_objects_fall_and_come_to_rest_on_the_floor_without_tunnelling() {
    for kind in ObjectKind::ALL {
        // fingers-up pose: the object drops off the palm side onto the floor
        let mut p = plant(kind.name(), GravityPose::X, false);
        let mut lowest = f64::INFINITY;
        for _ in 0..1500 {
            p.step().unwrap_or_else(|e| panic!("{kind:?}: {e}"));
            let o = p.object_state().expect("object");
            lowest = lowest.min(o.pose_world.translation.z);
        }
        let o = p.object_state().expect("object");
        assert!(lowest > -0.005, "{kind:?} went through the floor: {lowest}");
        assert!(o.linear_velocity.norm().is_finite());
    }
}

#[test]
fn mujoco_simulates_the_documented_mass_properties() {
    for kind in ObjectKind::ALL {
        let p = plant(kind.name(), GravityPose::Z, true);
        let model = p.mujoco().model();
        let body = model.name_to_id(mjOBJ_BODY, "object").expect("object body");
        let props = kind.mass_properties();
        assert!(
            (model.body_mass()[body] - props.rigid.mass).abs() < 1e-12,
            "{kind:?}"
        );
        let ipos = model.body_ipos()[body];
        for (mj, ours) in ipos.iter().zip(props.rigid.com.iter()) {
            assert!((mj - ours).abs() < 1e-12, "{kind:?} com");
        }
        let mut mj = model.body_inertia()[body];
        let mut ours = [
            props.rigid.inertia.x,
            props.rigid.inertia.y,
            props.rigid.inertia.z,
        ];
        mj.sort_by(f64::total_cmp);
        ours.sort_by(f64::total_cmp);
        for i in 0..3 {
            assert!(
                (mj[i] - ours[i]).abs() < 1e-12 * ours[i].max(1.0),
                "{kind:?} inertia {mj:?} vs {ours:?}"
            );
        }
        let subtree = model.body_subtreemass()[body];
        assert!(
            (subtree - props.total_mass()).abs() < 1e-12,
            "{kind:?} subtree {subtree}"
        );
        println!(
            "{:9} total {:.4} kg, rigid {:.4} kg, com {:?}, inertia {:?}",
            kind.name(),
            props.total_mass(),
            props.rigid.mass,
            props.rigid.com.as_slice(),
            props.rigid.inertia.as_slice()
        );
    }
}

/// The scene's friction impedance ratio reaches MuJoCo (the default, and a chosen one).
#[test]
fn mujoco_compiles_the_configured_impratio() {
    for impratio in [handsync_sim::DEFAULT_IMPRATIO, 1.0, 3.5] {
        let mut config = SceneConfig::named("cuboid").expect("cuboid");
        config.impratio = impratio;
        let plant = Plant::new(config, PlantOptions::default()).expect("compiles");
        assert_eq!(plant.mujoco().model_opt().impratio, impratio);
    }
}
