//! Applying disturbances to the MuJoCo state.

use handsync_hand::Finger;
use nalgebra::{UnitQuaternion, Vector3};

use super::Plant;
use crate::disturbance::Disturbance;
use crate::error::SimError;
use crate::objects::InternalJoint;
use crate::scene::PENDULUM_LENGTH;

impl Plant {
    /// Start a disturbance now.
    pub fn disturb(&mut self, disturbance: Disturbance) -> Result<(), SimError> {
        self.require_running()?;
        disturbance.validate().map_err(SimError::Disturbance)?;
        let now = self.data.time();
        match disturbance {
            Disturbance::BlockFinger { finger, duration_s } => {
                self.block_finger(finger, now + duration_s)
            }
            Disturbance::PushObject { force, duration_s } => {
                self.object_ids()?;
                self.active.push = Some((now + duration_s, force));
                Ok(())
            }
            Disturbance::PullFinger {
                finger,
                force,
                duration_s,
            } => {
                self.active.pull[finger.index()] = Some((now + duration_s, force));
                Ok(())
            }
            Disturbance::HangPendulum { mass_fraction } => self.hang_pendulum(mass_fraction),
            Disturbance::ShiftMass { displacement } => self.shift_mass(displacement),
        }
    }

    /// End every disturbance: unblock, stop forces, re-park the pendulum.
    pub fn clear_disturbances(&mut self) -> Result<(), SimError> {
        for finger in Finger::ALL {
            self.set_block(finger, false);
        }
        self.active.push = None;
        self.active.pull = [None; 4];
        if self.active.pendulum_hung {
            self.park_pendulum()?;
        }
        Ok(())
    }

    fn object_ids(&self) -> Result<&super::ids::ObjectIds, SimError> {
        self.ids
            .object
            .as_ref()
            .ok_or_else(|| SimError::Disturbance("this scene has no object".into()))
    }

    fn set_block(&mut self, finger: Finger, on: bool) {
        for j in 0..4 {
            let k = 4 * finger.index() + j;
            self.data.eq_active_mut()[self.ids.block_eq[k]] = on;
        }
        self.active.block_until[finger.index()] = None;
    }

    fn block_finger(&mut self, finger: Finger, until: f64) -> Result<(), SimError> {
        for j in 0..4 {
            let k = 4 * finger.index() + j;
            let q = self.data.qpos()[self.ids.hand_qpos[k]];
            let eq = self.ids.block_eq[k];
            // SAFETY: only a value of an existing equality's data is changed; no size, index
            // or address table of the model changes. polycoef[0] is the held angle (the joint's
            // reference qpos0 is 0).
            unsafe {
                self.data.model_mut().eq_data_mut()[eq][0] = q;
            }
            self.data.eq_active_mut()[eq] = true;
        }
        self.active.block_until[finger.index()] = Some(until);
        Ok(())
    }

    fn hang_pendulum(&mut self, mass_fraction: f64) -> Result<(), SimError> {
        let o = self.object_ids()?.clone();
        let total = self.scene.object.map_or(0.0, |(_, p)| p.total_mass());
        let mass = mass_fraction * total;
        let i = 0.4 * mass * 0.01 * 0.01;
        // SAFETY: mass and inertia values of an existing body change; sizes and addresses do not.
        unsafe {
            let model = self.data.model_mut();
            model.body_mass_mut()[o.pendulum_body] = mass;
            model.body_inertia_mut()[o.pendulum_body] = [i, i, i];
        }
        let (qpos, qvel) = {
            let q = self.data.qpos();
            let v = self.data.qvel();
            (
                [q[o.qpos], q[o.qpos + 1], q[o.qpos + 2]],
                [v[o.dof], v[o.dof + 1], v[o.dof + 2]],
            )
        };
        {
            let q = self.data.qpos_mut();
            q[o.pendulum_qpos] = qpos[0];
            q[o.pendulum_qpos + 1] = qpos[1];
            q[o.pendulum_qpos + 2] = qpos[2] - PENDULUM_LENGTH;
            q[o.pendulum_qpos + 3..o.pendulum_qpos + 7].copy_from_slice(&[1.0, 0.0, 0.0, 0.0]);
        }
        {
            let v = self.data.qvel_mut();
            v[o.pendulum_dof..o.pendulum_dof + 3].copy_from_slice(&qvel);
            v[o.pendulum_dof + 3..o.pendulum_dof + 6].fill(0.0);
        }
        let eq = self.data.eq_active_mut();
        eq[o.park_eq] = false;
        eq[o.wire_eq] = true;
        self.active.pendulum_hung = true;
        self.data.forward();
        Ok(())
    }

    fn park_pendulum(&mut self) -> Result<(), SimError> {
        let o = self.object_ids()?.clone();
        let qpos0: [f64; 7] = {
            let q0 = self.data.model().qpos0();
            std::array::from_fn(|i| q0[o.pendulum_qpos + i])
        };
        self.data.qpos_mut()[o.pendulum_qpos..o.pendulum_qpos + 7].copy_from_slice(&qpos0);
        self.data.qvel_mut()[o.pendulum_dof..o.pendulum_dof + 6].fill(0.0);
        let eq = self.data.eq_active_mut();
        eq[o.wire_eq] = false;
        eq[o.park_eq] = true;
        self.active.pendulum_hung = false;
        self.data.forward();
        Ok(())
    }

    fn shift_mass(&mut self, d: Vector3<f64>) -> Result<(), SimError> {
        let o = self.object_ids()?.clone();
        let internal = self
            .scene
            .object
            .and_then(|(_, p)| p.internal)
            .ok_or_else(|| SimError::Disturbance("this object has no internal mass".into()))?;
        match internal.joint {
            InternalJoint::Slides { .. } => {
                for axis in 0..3 {
                    if let Some((adr, _, jid)) = o.internal[axis] {
                        let [lo, hi] = self.data.model().jnt_range()[jid];
                        let q = &mut self.data.qpos_mut()[adr];
                        *q = (*q + d[axis]).clamp(lo, hi);
                    }
                }
            }
            InternalJoint::Pendulum { length, .. } => {
                // Bob offset from the pivot: R_x(a) R_y(b) (0, 0, −L); move it by d (x, y).
                let (Some((ax, _, _)), Some((ay, _, _))) = (o.internal[0], o.internal[1]) else {
                    return Err(SimError::MissingElement("internal pendulum joints".into()));
                };
                let (a, b) = (self.data.qpos()[ax], self.data.qpos()[ay]);
                let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a)
                    * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), b);
                let bob = r * Vector3::new(0.0, 0.0, -length) + Vector3::new(d.x, d.y, 0.0);
                let s = |v: f64| (v / length).clamp(-1.0, 1.0);
                let b_new = (-s(bob.x)).asin();
                let a_new = (s(bob.y) / b_new.cos().max(1e-6)).clamp(-1.0, 1.0).asin();
                let q = self.data.qpos_mut();
                q[ax] = a_new;
                q[ay] = b_new;
            }
        }
        self.data.forward();
        Ok(())
    }

    /// Apply forces and expire timed disturbances (called before each step).
    pub(super) fn apply_disturbances(&mut self, t: f64) {
        for finger in Finger::ALL {
            if self.active.block_until[finger.index()].is_some_and(|until| t >= until) {
                self.set_block(finger, false);
            }
        }
        if self.active.push.is_some_and(|(until, _)| t >= until) {
            self.active.push = None;
        }
        for pull in self.active.pull.iter_mut() {
            if pull.is_some_and(|(until, _)| t >= until) {
                *pull = None;
            }
        }
        let push = self.active.push;
        let pull = self.active.pull;
        let object_body = self.ids.object.as_ref().map(|o| o.body);
        let tips = self.ids.tip_body;
        let xfrc = self.data.xfrc_applied_mut();
        if let Some(body) = object_body {
            xfrc[body] = [0.0; 6];
            if let Some((_, f)) = push {
                xfrc[body][..3].copy_from_slice(f.as_slice());
            }
        }
        for (i, &body) in tips.iter().enumerate() {
            xfrc[body] = [0.0; 6];
            if let Some((_, f)) = pull[i] {
                xfrc[body][..3].copy_from_slice(f.as_slice());
            }
        }
    }
}
