//! Kinematic frames: the plant posed, not integrated (the demonstration teacher,
//! [`crate::teacher`]), and the hand held at its start.

use nalgebra::{Isometry3, Quaternion, UnitQuaternion, Vector3};

use super::{Lifecycle, Plant};
use crate::error::SimError;

impl Plant {
    /// Puts the hand's joints back at the scene's start configuration with zero velocity
    /// (before a step: `handsync-sim --hold-hand` until the first ACTIVE command). The object
    /// and the wrist are left as they are.
    pub fn hold_hand_at_start(&mut self) -> Result<(), SimError> {
        self.require_running()?;
        let q0 = self.scene.config.initial_hand_q;
        let ids = &self.ids;
        let qpos = self.data.qpos_mut();
        for (&a, &q) in ids.hand_qpos.iter().zip(&q0) {
            qpos[a] = q;
        }
        let qvel = self.data.qvel_mut();
        for &d in &ids.hand_dof {
            qvel[d] = 0.0;
        }
        Ok(())
    }

    /// One demonstration frame: sets the 16 hand joints (model order) and the object's pose
    /// in the palm frame directly, advances the clock by one physics step and recomputes
    /// positions, contacts and contact forces (MuJoCo's `mj_forward`; nothing is
    /// integrated). Velocities are the finite differences over the step (zero on the first
    /// frame). The weld that holds the object is released; no torque is applied. Tactile
    /// frames are produced when due, as in [`Plant::step`].
    pub fn pose_kinematically(
        &mut self,
        hand_q: &[f64; 16],
        object_in_palm: &Isometry3<f64>,
    ) -> Result<(), SimError> {
        self.require_running()?;
        if hand_q.iter().any(|q| !q.is_finite())
            || !object_in_palm
                .translation
                .vector
                .iter()
                .all(|v| v.is_finite())
            || !object_in_palm.rotation.coords.iter().all(|v| v.is_finite())
        {
            return Err(SimError::Config("kinematic frame is not finite".into()));
        }
        let dt = self.timestep();
        let first = self.kinematic_frames == 0;
        let world = self.palm_pose() * object_in_palm;
        let ids = &self.ids;
        let old_hand: [f64; 16] = std::array::from_fn(|k| self.data.qpos()[ids.hand_qpos[k]]);
        let old_object = ids.object.as_ref().map(|o| {
            let p = &self.data.qpos()[o.qpos..o.qpos + 7];
            (
                Vector3::new(p[0], p[1], p[2]),
                UnitQuaternion::from_quaternion(Quaternion::new(p[3], p[4], p[5], p[6])),
            )
        });
        {
            let qpos = self.data.qpos_mut();
            for (&a, &q) in ids.hand_qpos.iter().zip(hand_q) {
                qpos[a] = q;
            }
            if let Some(o) = ids.object.as_ref() {
                let (t, r) = (world.translation.vector, world.rotation);
                qpos[o.qpos..o.qpos + 7].copy_from_slice(&[t.x, t.y, t.z, r.w, r.i, r.j, r.k]);
            }
        }
        let qvel = self.data.qvel_mut();
        for ((&d, &q), old) in ids.hand_dof.iter().zip(hand_q).zip(old_hand) {
            qvel[d] = if first { 0.0 } else { (q - old) / dt };
        }
        if let (Some(o), Some((old_pos, old_rot))) = (ids.object.as_ref(), old_object) {
            // Free joint: linear velocity in the world, angular velocity in the body frame.
            let (v, w) = if first {
                (Vector3::zeros(), Vector3::zeros())
            } else {
                (
                    (world.translation.vector - old_pos) / dt,
                    (old_rot.inverse() * world.rotation).scaled_axis() / dt,
                )
            };
            qvel[o.dof..o.dof + 6].copy_from_slice(&[v.x, v.y, v.z, w.x, w.y, w.z]);
        }
        if self.object_held() {
            self.release_object()?;
        }
        self.data.ctrl_mut().fill(0.0);
        let t = self.data.time() + dt;
        self.data.set_time(t);
        self.data.forward();
        if !self.data.qacc().iter().all(|x| x.is_finite()) {
            self.phase = Lifecycle::Stopped;
            return Err(SimError::Diverged(t));
        }
        self.kinematic_frames += 1;
        self.read_contacts();
        if self.data.time() + 1e-12 >= self.next_tactile {
            self.produce_tactile();
            while self.next_tactile <= self.data.time() + 1e-12 {
                self.next_tactile += 1.0 / crate::plant::TACTILE_RATE_HZ;
            }
        }
        Ok(())
    }
}
