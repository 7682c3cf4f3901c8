//! handsync-hand's fingertip FK and translational Jacobians against MuJoCo's own
//! (mj_kinematics + mj_comPos, mj_jacSite) on random configurations within the joint limits,
//! in the palm frame, to 1e-9. Done on the hand file alone and inside the sim scene (wrist at
//! random angles, so the palm-frame conversion is exercised too).

use handsync_hand::{Finger, HandModel};
use handsync_sim::{GravityPose, SceneConfig, build_scene};
use mujoco_rs::mujoco_c::_mjtObjBase::{mjOBJ_BODY, mjOBJ_JOINT, mjOBJ_SITE};
use mujoco_rs::prelude::*;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TOL: f64 = 1e-9;
const CONFIGS: usize = 200;

fn check(mjcf: &str, wrist: Option<&str>, seed: u64) -> (f64, f64) {
    let hand = HandModel::allegro_left();
    let model = MjModel::from_xml_string(mjcf).expect("MuJoCo compiles the model");
    let mut data = MjData::new(Box::new(model));
    let palm = data.model().name_to_id(mjOBJ_BODY, "palm").expect("palm");
    let wrist_adr = wrist.map(|w| {
        let j = data
            .model()
            .name_to_id(mjOBJ_JOINT, w)
            .expect("wrist joint");
        data.model().jnt_qposadr()[j] as usize
    });
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut worst_p, mut worst_j) = (0.0f64, 0.0f64);
    for _ in 0..CONFIGS {
        let mut q = [[0.0; 4]; 4];
        for f in Finger::ALL {
            for (j, name) in hand.joint_names(f).iter().enumerate() {
                let (lo, hi) = hand.joint_limits(f)[j];
                let v = rng.random_range(lo..=hi);
                q[f.index()][j] = v;
                let jid = data.model().name_to_id(mjOBJ_JOINT, name).expect("joint");
                let adr = data.model().jnt_qposadr()[jid] as usize;
                data.qpos_mut()[adr] = v;
            }
        }
        if let Some(adr) = wrist_adr {
            data.qpos_mut()[adr] = rng.random_range(-3.0..3.0);
        }
        data.kinematics();
        data.com_pos();
        let xp = data.xpos()[palm];
        let xm = data.xmat()[palm];
        let r_palm = Matrix3::new(
            xm[0], xm[1], xm[2], xm[3], xm[4], xm[5], xm[6], xm[7], xm[8],
        );
        let p_palm = Vector3::new(xp[0], xp[1], xp[2]);
        let nv = data.model().ffi().nv as usize;
        for f in Finger::ALL {
            let site = data
                .model()
                .name_to_id(mjOBJ_SITE, &format!("{}_tip", f.prefix()))
                .expect("site");
            let sp = data.site_xpos()[site];
            let mujoco_p = r_palm.transpose() * (Vector3::new(sp[0], sp[1], sp[2]) - p_palm);
            let qf = SVector::<f64, 4>::from(q[f.index()]);
            let (pose, jac) = hand.fingertip_pose_and_jacobian(f, &qf);
            worst_p = worst_p.max((pose.translation.vector - mujoco_p).amax());

            let sm = data.site_xmat()[site];
            let mujoco_r = r_palm.transpose()
                * Matrix3::new(
                    sm[0], sm[1], sm[2], sm[3], sm[4], sm[5], sm[6], sm[7], sm[8],
                );
            worst_p = worst_p.max((pose.rotation.to_rotation_matrix().matrix() - mujoco_r).amax());

            let (jacp, _) = data.jac_site(true, false, site);
            let mut mj = SMatrix::<f64, 3, 4>::zeros();
            for (j, name) in hand.joint_names(f).iter().enumerate() {
                let jid = data.model().name_to_id(mjOBJ_JOINT, name).expect("joint");
                let dof = data.model().jnt_dofadr()[jid] as usize;
                let col = Vector3::new(jacp[dof], jacp[nv + dof], jacp[2 * nv + dof]);
                mj.set_column(j, &(r_palm.transpose() * col));
            }
            worst_j = worst_j.max((jac - mj).amax());
        }
    }
    (worst_p, worst_j)
}

#[test]
fn fk_and_jacobians_match_mujoco_on_the_hand_file() {
    let (p, j) = check(handsync_hand::ALLEGRO_LEFT_MJCF, None, 1);
    println!("hand file: max |Δpose| = {p:.3e}, max |ΔJ| = {j:.3e}");
    assert!(p <= TOL && j <= TOL, "pose {p:e}, jacobian {j:e}");
}

#[test]
fn fk_and_jacobians_match_mujoco_in_the_scene_with_the_wrist_turned() {
    let mut config = SceneConfig::named("hand").expect("hand scene");
    config.gravity = GravityPose::Y;
    let scene = build_scene(&config).expect("scene");
    let (p, j) = check(&scene.mjcf, Some("wrist"), 2);
    println!("scene: max |Δpose| = {p:.3e}, max |ΔJ| = {j:.3e}");
    assert!(p <= TOL && j <= TOL, "pose {p:e}, jacobian {j:e}");
}

#[test]
fn joint_and_torque_limits_match_the_compiled_model() {
    let hand = HandModel::allegro_left();
    let model = MjModel::from_xml_string(handsync_hand::ALLEGRO_LEFT_MJCF).expect("compiles");
    for f in Finger::ALL {
        for (j, name) in hand.joint_names(f).iter().enumerate() {
            let jid = model.name_to_id(mjOBJ_JOINT, name).expect("joint");
            let [lo, hi] = model.jnt_range()[jid];
            assert_eq!((lo, hi), hand.joint_limits(f)[j], "{name}");
        }
    }
    for range in model.actuator_ctrlrange() {
        assert_eq!(*range, [-0.7, 0.7]);
    }
}
