//! MuJoCo indices of everything the plant touches, looked up once by name.

use handsync_hand::{Finger, HandModel};
use mujoco_rs::prelude::*;

use crate::error::SimError;

#[derive(Debug, Clone)]
pub(crate) struct ObjectIds {
    pub body: usize,
    pub qpos: usize,
    pub dof: usize,
    /// Internal mass joints: (qpos address, dof address, joint id), x y [z].
    pub internal: [Option<(usize, usize, usize)>; 3],
    pub hold_eq: usize,
    pub pendulum_body: usize,
    pub pendulum_qpos: usize,
    pub pendulum_dof: usize,
    pub park_eq: usize,
    pub wire_eq: usize,
}

#[derive(Debug, Clone)]
pub(crate) struct Ids {
    pub hand_qpos: [usize; 16],
    pub hand_dof: [usize; 16],
    pub hand_act: [usize; 16],
    pub block_eq: [usize; 16],
    pub wrist_qpos: usize,
    pub wrist_dof: usize,
    pub wrist_act: usize,
    pub palm_body: usize,
    pub tip_site: [usize; 4],
    pub tip_body: [usize; 4],
    pub tip_geom: [usize; 4],
    pub object: Option<ObjectIds>,
}

fn id(model: &MjModel, kind: MjtObjBase, name: &str) -> Result<usize, SimError> {
    model
        .name_to_id(kind, name)
        .ok_or_else(|| SimError::MissingElement(name.to_string()))
}

impl Ids {
    pub(crate) fn lookup(
        model: &MjModel,
        hand: &HandModel,
        with_object: bool,
    ) -> Result<Ids, SimError> {
        use mujoco_rs::mujoco_c::_mjtObjBase::*;
        let mut hand_qpos = [0; 16];
        let mut hand_dof = [0; 16];
        let mut hand_act = [usize::MAX; 16];
        let mut block_eq = [0; 16];
        let trnid = model.actuator_trnid();
        for finger in Finger::ALL {
            for (j, name) in hand.joint_names(finger).iter().enumerate() {
                let k = 4 * finger.index() + j;
                let jid = id(model, mjOBJ_JOINT, name)?;
                hand_qpos[k] = model.jnt_qposadr()[jid] as usize;
                hand_dof[k] = model.jnt_dofadr()[jid] as usize;
                hand_act[k] = trnid
                    .iter()
                    .position(|t| t[0] as usize == jid)
                    .ok_or_else(|| SimError::MissingElement(format!("actuator of {name}")))?;
                block_eq[k] = id(model, mjOBJ_EQUALITY, &format!("block_{name}"))?;
            }
        }
        let wrist = id(model, mjOBJ_JOINT, "wrist")?;
        let wrist_act = id(model, mjOBJ_ACTUATOR, "wrist")?;
        let mut tip_site = [0; 4];
        let mut tip_body = [0; 4];
        let mut tip_geom = [0; 4];
        for finger in Finger::ALL {
            let name = format!("{}_tip", finger.prefix());
            tip_site[finger.index()] = id(model, mjOBJ_SITE, &name)?;
            tip_body[finger.index()] = id(model, mjOBJ_BODY, &name)?;
            tip_geom[finger.index()] = id(model, mjOBJ_GEOM, &name)?;
        }
        let object = if with_object {
            let body = id(model, mjOBJ_BODY, "object")?;
            let joint = id(model, mjOBJ_JOINT, "object")?;
            let mut internal = [None; 3];
            for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                if let Some(j) = model.name_to_id(mjOBJ_JOINT, &format!("internal_{axis}")) {
                    internal[i] = Some((
                        model.jnt_qposadr()[j] as usize,
                        model.jnt_dofadr()[j] as usize,
                        j,
                    ));
                }
            }
            let pendulum = id(model, mjOBJ_JOINT, "pendulum")?;
            Some(ObjectIds {
                body,
                qpos: model.jnt_qposadr()[joint] as usize,
                dof: model.jnt_dofadr()[joint] as usize,
                internal,
                hold_eq: id(model, mjOBJ_EQUALITY, "object_hold")?,
                pendulum_body: id(model, mjOBJ_BODY, "pendulum")?,
                pendulum_qpos: model.jnt_qposadr()[pendulum] as usize,
                pendulum_dof: model.jnt_dofadr()[pendulum] as usize,
                park_eq: id(model, mjOBJ_EQUALITY, "pendulum_park")?,
                wire_eq: id(model, mjOBJ_EQUALITY, "pendulum_wire")?,
            })
        } else {
            None
        };
        Ok(Ids {
            hand_qpos,
            hand_dof,
            hand_act,
            block_eq,
            wrist_qpos: model.jnt_qposadr()[wrist] as usize,
            wrist_dof: model.jnt_dofadr()[wrist] as usize,
            wrist_act,
            palm_body: id(model, mjOBJ_BODY, "palm")?,
            tip_site,
            tip_body,
            tip_geom,
            object,
        })
    }
}
