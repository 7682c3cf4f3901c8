//! What the plant reports: joint state, object pose and twist, ground-truth contacts and
//! synthetic BioTac frames.

use handsync_hand::Finger;
use handsync_hand::biotac::{BiotacContact, BiotacReading};
use nalgebra::{
    Isometry3, Matrix3, Quaternion, Rotation3, SVector, Translation3, UnitQuaternion, Vector3,
};

use super::Plant;
use crate::contacts::{ContactAccumulator, FingertipContact};

/// Joint state of the 16 hand joints (model order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState {
    /// Simulated time (s).
    pub time: f64,
    /// Joint positions (rad).
    pub q: SVector<f64, 16>,
    /// Joint velocities (rad/s).
    pub qd: SVector<f64, 16>,
    /// Torque the motors applied in the last step (N·m), after clamping.
    pub tau: SVector<f64, 16>,
}

/// Object pose and twist (the motion-capture stand-in).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectState {
    /// Simulated time (s).
    pub time: f64,
    /// Pose in the world frame.
    pub pose_world: Isometry3<f64>,
    /// Pose in the palm frame (the hand frame the controller works in).
    pub pose_palm: Isometry3<f64>,
    /// Linear velocity of the object frame's origin, world frame (m/s).
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity, world frame (rad/s).
    pub angular_velocity: Vector3<f64>,
}

/// One synthetic BioTac frame of one finger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TactileFrame {
    /// Simulated time (s).
    pub time: f64,
    /// The finger.
    pub finger: Finger,
    /// Electrode impedances and fluid pressure.
    pub reading: BiotacReading,
    /// Always true: produced by the synthetic model in handsync_hand::biotac.
    pub synthetic: bool,
}

fn rotation_from_xmat(m: &[f64; 9]) -> UnitQuaternion<f64> {
    let r = Matrix3::new(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r))
}

impl Plant {
    /// The hand's joint state now.
    pub fn joint_state(&self) -> JointState {
        let (qpos, qvel, force) = (
            self.data.qpos(),
            self.data.qvel(),
            self.data.actuator_force(),
        );
        JointState {
            time: self.data.time(),
            q: SVector::from_fn(|k, _| qpos[self.ids.hand_qpos[k]]),
            qd: SVector::from_fn(|k, _| qvel[self.ids.hand_dof[k]]),
            tau: SVector::from_fn(|k, _| force[self.ids.hand_act[k]]),
        }
    }

    /// Wrist angle (rad).
    pub fn wrist_angle(&self) -> f64 {
        self.data.qpos()[self.ids.wrist_qpos]
    }

    /// Wrist angular velocity (rad/s).
    pub fn wrist_velocity(&self) -> f64 {
        self.data.qvel()[self.ids.wrist_dof]
    }

    /// Palm pose in the world at the current wrist angle.
    pub fn palm_pose(&self) -> Isometry3<f64> {
        self.scene.mount.palm_in_world(self.wrist_angle())
    }

    /// The object's state now (`None` in the hand-only scene).
    pub fn object_state(&self) -> Option<ObjectState> {
        let o = self.ids.object.as_ref()?;
        let (qpos, qvel) = (self.data.qpos(), self.data.qvel());
        let p = &qpos[o.qpos..o.qpos + 7];
        let rotation = UnitQuaternion::from_quaternion(Quaternion::new(p[3], p[4], p[5], p[6]));
        let pose_world = Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), rotation);
        let v = &qvel[o.dof..o.dof + 6];
        Some(ObjectState {
            time: self.data.time(),
            pose_world,
            pose_palm: self.palm_pose().inverse() * pose_world,
            linear_velocity: Vector3::new(v[0], v[1], v[2]),
            // free-joint angular velocity is in the body frame
            angular_velocity: rotation * Vector3::new(v[3], v[4], v[5]),
        })
    }

    /// The object's twist relative to the palm, in palm coordinates: `(v, ω)` with `v` the
    /// velocity of the object frame's origin as seen from the (turning) palm and `ω` the
    /// angular velocity relative to the palm. The palm turns with the wrist hinge about its own
    /// z axis through [`crate::WRIST_PIVOT_IN_PALM`], at the wrist's angular velocity.
    pub fn object_twist_in_palm(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let o = self.object_state()?;
        let palm = self.palm_pose();
        let omega_palm = palm.rotation * Vector3::z() * self.wrist_velocity();
        let pivot = palm
            .transform_point(&crate::scene::WRIST_PIVOT_IN_PALM.into())
            .coords;
        let carried = omega_palm.cross(&(o.pose_world.translation.vector - pivot));
        let inv = palm.rotation.inverse();
        Some((
            inv * (o.linear_velocity - carried),
            inv * (o.angular_velocity - omega_palm),
        ))
    }

    /// Ground-truth fingertip contacts of the last step, world frame (model finger order):
    /// everything each fingertip touches (the object, another finger, the floor), what a
    /// tactile sensor on it feels. Positions are those at the start of the step, forces the
    /// step's solved contact forces.
    pub fn fingertip_contacts(&self) -> &[Option<FingertipContact>; 4] {
        &self.contacts
    }

    /// The same contacts in the palm frame (of the same instant).
    pub fn fingertip_contacts_in_palm(&self) -> [Option<FingertipContact>; 4] {
        let palm = self.body_pose(self.ids.palm_body);
        self.contacts.map(|c| c.map(|c| c.expressed_in(&palm)))
    }

    /// Ground-truth contacts of each fingertip with the object only (its body and the bodies
    /// inside it), world frame: the contacts a grasp is made of. A fingertip pressed against
    /// a neighbouring finger shows in [`Plant::fingertip_contacts`] but not here.
    pub fn object_contacts(&self) -> &[Option<FingertipContact>; 4] {
        &self.object_contacts
    }

    /// [`Plant::object_contacts`] in the palm frame (of the same instant).
    pub fn object_contacts_in_palm(&self) -> [Option<FingertipContact>; 4] {
        let palm = self.body_pose(self.ids.palm_body);
        self.object_contacts
            .map(|c| c.map(|c| c.expressed_in(&palm)))
    }

    /// A body's pose from MuJoCo's last kinematics pass (the start of the last step).
    fn body_pose(&self, body: usize) -> Isometry3<f64> {
        let p = self.data.xpos()[body];
        let q = self.data.xquat()[body];
        Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
        )
    }

    fn site_pose(&self, site: usize) -> Isometry3<f64> {
        let p = self.data.site_xpos()[site];
        Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            rotation_from_xmat(&self.data.site_xmat()[site]),
        )
    }

    pub(super) fn read_contacts(&mut self) {
        let mut acc = [ContactAccumulator::default(); 4];
        let mut on_object = [ContactAccumulator::default(); 4];
        let object_body = self.ids.object.as_ref().map(|o| o.body as i32);
        for (i, c) in self.data.contact().iter().enumerate() {
            let Some(finger) = self
                .ids
                .tip_geom
                .iter()
                .position(|&g| g as i32 == c.geom1 || g as i32 == c.geom2)
            else {
                continue;
            };
            let local = self.data.contact_force(i);
            let f = &c.frame;
            let normal = Vector3::new(f[0], f[1], f[2]);
            let t1 = Vector3::new(f[3], f[4], f[5]);
            let t2 = Vector3::new(f[6], f[7], f[8]);
            // Force on geom2 from geom1, world frame; the normal points from geom1 to geom2.
            let on_geom2 = normal * local[0] + t1 * local[1] + t2 * local[2];
            let point = Vector3::new(c.pos[0], c.pos[1], c.pos[2]);
            let (other, normal, force) = if self.ids.tip_geom[finger] as i32 == c.geom1 {
                (c.geom2, normal, on_geom2)
            } else {
                (c.geom1, -normal, -on_geom2)
            };
            acc[finger].add(point, normal, force);
            let model = self.data.model();
            let root = model.body_rootid()[model.geom_bodyid()[other as usize] as usize];
            if Some(root) == object_body {
                on_object[finger].add(point, normal, force);
            }
        }
        self.contacts = acc.map(|a| a.finish());
        self.object_contacts = on_object.map(|a| a.finish());
    }

    pub(super) fn produce_tactile(&mut self) {
        let time = self.data.time();
        let mut frames = [TactileFrame {
            time,
            finger: Finger::Index,
            reading: BiotacReading {
                electrodes: [0.0; 19],
                pressure: 0.0,
            },
            synthetic: true,
        }; 4];
        for finger in Finger::ALL {
            let i = finger.index();
            let site = self.site_pose(self.ids.tip_site[i]);
            let contact = self.contacts[i].filter(|c| c.normal_force > 0.0).map(|c| {
                let local = c.expressed_in(&site);
                // BioTac input: the force the object exerts ON the fingertip.
                BiotacContact {
                    point: local.point,
                    normal: local.normal,
                    force: -local.force,
                }
            });
            // Inputs come from MuJoCo (finite unless diverged, which step() catches first);
            // fall back to the no-contact reading rather than failing the step.
            let reading = match self.biotac[i].read(contact.as_ref()) {
                Ok(r) => r,
                Err(_) => self.biotac[i].expected(None).unwrap_or(BiotacReading {
                    electrodes: [0.0; 19],
                    pressure: 0.0,
                }),
            };
            frames[i] = TactileFrame {
                time,
                finger,
                reading,
                synthetic: true,
            };
        }
        self.tactile = Some(frames);
    }

    /// The latest 60 Hz tactile frames, if new ones were produced since the last call.
    pub fn take_tactile(&mut self) -> Option<[TactileFrame; 4]> {
        self.tactile.take()
    }

    /// Fingertip site pose in the palm frame as MuJoCo computed it (last kinematics pass).
    pub fn fingertip_pose_mujoco(&self, finger: Finger) -> Isometry3<f64> {
        self.body_pose(self.ids.palm_body).inverse()
            * self.site_pose(self.ids.tip_site[finger.index()])
    }
}
