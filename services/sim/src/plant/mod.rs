//! The plant: a MuJoCo simulation of the scene, with the lifecycle new → start → step → stop.
//!
//! Each [`Plant::step`] is one MuJoCo `mj_step` of the scene's timestep: the last accepted
//! torque command is held (zero-order hold), the wrist servo follows its profile, timed
//! disturbances are applied or expire, ground-truth fingertip contacts are read from the
//! step's solved contacts, and synthetic BioTac frames are produced at 60 Hz.

mod disturb;
mod ids;
mod kinematic;
mod readout;

pub use readout::{JointState, ObjectState, TactileFrame};

use handsync_hand::HandModel;
use handsync_hand::biotac::{BiotacModel, BiotacParams};
use mujoco_rs::prelude::*;
use nalgebra::Vector3;

use crate::command::{CommandStats, TorqueGate};
use crate::contacts::FingertipContact;
use crate::disturbance::ActiveDisturbances;
use crate::error::{CommandError, SimError};
use crate::scene::{Scene, SceneConfig, build_scene};
use crate::wrist::WristProfile;
use ids::Ids;

/// Tactile frame rate of the BioTacs (Section VII: 60 Hz).
pub const TACTILE_RATE_HZ: f64 = 60.0;

/// Options beyond the scene.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlantOptions {
    /// Seed of the synthetic BioTac noise (finger i uses seed + i).
    pub seed: u64,
    /// The synthetic BioTac's coefficients.
    pub biotac: BiotacParams,
}

/// Where the plant is in its lifecycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lifecycle {
    /// Built, not started.
    Created,
    /// Stepping.
    Running,
    /// Stopped; `start` runs again from the start state.
    Stopped,
}

impl Lifecycle {
    fn name(self) -> &'static str {
        match self {
            Lifecycle::Created => "created",
            Lifecycle::Running => "running",
            Lifecycle::Stopped => "stopped",
        }
    }
}

/// The simulated hand, wrist and object.
pub struct Plant {
    data: MjData<Box<MjModel>>,
    scene: Scene,
    hand: HandModel,
    ids: Ids,
    phase: Lifecycle,
    gate: TorqueGate,
    torque: [f64; 16],
    wrist: WristProfile,
    active: ActiveDisturbances,
    contacts: [Option<FingertipContact>; 4],
    object_contacts: [Option<FingertipContact>; 4],
    biotac: [BiotacModel; 4],
    next_tactile: f64,
    tactile: Option<[TactileFrame; 4]>,
    bad_qacc_seen: i32,
    /// Kinematic frames since start ([`Plant::pose_kinematically`]).
    kinematic_frames: u64,
}

impl Plant {
    /// Build and compile the scene (does not start it).
    pub fn new(config: SceneConfig, options: PlantOptions) -> Result<Plant, SimError> {
        let scene = build_scene(&config)?;
        let hand = HandModel::from_mjcf_str(
            config
                .hand_mjcf
                .as_deref()
                .unwrap_or(handsync_hand::ALLEGRO_LEFT_MJCF),
        )?;
        let model =
            MjModel::from_xml_string(&scene.mjcf).map_err(|e| SimError::Compile(e.to_string()))?;
        let ids = Ids::lookup(&model, &hand, scene.object.is_some())?;
        let ranges = model.actuator_ctrlrange();
        let gate = TorqueGate::new(std::array::from_fn(|k| {
            (ranges[ids.hand_act[k]][0], ranges[ids.hand_act[k]][1])
        }));
        let data = MjData::try_new(Box::new(model)).map_err(|e| SimError::Data(e.to_string()))?;
        let biotac = std::array::from_fn(|i| {
            let finger = handsync_hand::Finger::ALL[i];
            BiotacModel::new(
                hand.fingertip_capsule(finger),
                Vector3::x(),
                options.biotac,
                options.seed.wrapping_add(i as u64),
            )
        });
        Ok(Plant {
            data,
            scene,
            hand,
            ids,
            phase: Lifecycle::Created,
            gate,
            torque: [0.0; 16],
            wrist: WristProfile::hold(0.0),
            active: ActiveDisturbances::default(),
            contacts: [None; 4],
            object_contacts: [None; 4],
            biotac,
            next_tactile: 0.0,
            tactile: None,
            bad_qacc_seen: 0,
            kinematic_frames: 0,
        })
    }

    /// Reset to the scene's start state (initial hand configuration, object held if
    /// configured, no disturbance, zero torque) and run.
    pub fn start(&mut self) -> Result<(), SimError> {
        self.data.reset();
        let q0 = self.scene.config.initial_hand_q;
        let qpos = self.data.qpos_mut();
        for (k, &adr) in self.ids.hand_qpos.iter().enumerate() {
            qpos[adr] = q0[k];
        }
        self.torque = [0.0; 16];
        self.gate.reset_sequence();
        self.wrist = WristProfile::hold(0.0);
        self.active = ActiveDisturbances::default();
        self.contacts = [None; 4];
        self.object_contacts = [None; 4];
        self.tactile = None;
        self.next_tactile = 1.0 / TACTILE_RATE_HZ;
        self.bad_qacc_seen = self.bad_qacc_count();
        self.kinematic_frames = 0;
        self.hang_internal_pendulum_at_rest();
        self.data.forward();
        self.phase = Lifecycle::Running;
        Ok(())
    }

    /// Start the glass's sloshing pendulum at its equilibrium (hanging along gravity), so the
    /// water is at rest in whatever pose the glass starts: R_x(a)·R_y(b)·(0,0,−1) = ĝ (object
    /// frame) gives b = asin(−ĝx), a = atan2(ĝy, −ĝz).
    fn hang_internal_pendulum_at_rest(&mut self) {
        let (Some(o), Some(start)) = (self.ids.object.as_ref(), self.scene.object_start) else {
            return;
        };
        let is_pendulum = self
            .scene
            .object
            .and_then(|(_, p)| p.internal)
            .is_some_and(|m| matches!(m.joint, crate::objects::InternalJoint::Pendulum { .. }));
        let (Some((ax, _, _)), Some((ay, _, _))) = (o.internal[0], o.internal[1]) else {
            return;
        };
        if !is_pendulum {
            return;
        }
        let g = start.rotation.inverse() * -Vector3::z();
        let b = (-g.x).clamp(-1.0, 1.0).asin();
        let a = g.y.atan2(-g.z);
        let q = self.data.qpos_mut();
        q[ax] = a;
        q[ay] = b;
    }

    /// Stop stepping; `start` runs again from the start state.
    pub fn stop(&mut self) {
        self.phase = Lifecycle::Stopped;
    }

    /// Where the plant is in its lifecycle.
    pub fn lifecycle(&self) -> Lifecycle {
        self.phase
    }

    fn require_running(&self) -> Result<(), SimError> {
        if self.phase == Lifecycle::Running {
            Ok(())
        } else {
            Err(SimError::Lifecycle {
                expected: "running",
                actual: self.phase.name(),
            })
        }
    }

    /// Submit 16 joint torques (N·m, model order ff mf rf th). Wrong length or NaN/inf are
    /// rejected and counted, values are clamped to the motors' ranges; with `seq`, a sequence
    /// number not newer than the last accepted one is rejected as stale. Held until the next.
    pub fn command(&mut self, seq: Option<u64>, tau: &[f64]) -> Result<(), CommandError> {
        self.gate.admit(seq, tau, &mut self.torque)
    }

    /// As [`Plant::command`], with the header's sequence and stamp: a stale command (the rule:
    /// [`crate::CommandOrder`]) is rejected and counted.
    pub fn command_ordered(
        &mut self,
        order: crate::CommandOrder,
        tau: &[f64],
    ) -> Result<(), CommandError> {
        self.gate.admit_ordered(Some(order), tau, &mut self.torque)
    }

    /// Command sessions started so far (a restarted controller starts one).
    pub fn command_sessions(&self) -> u64 {
        self.gate.sessions()
    }

    /// What the torque gate counted.
    pub fn command_stats(&self) -> CommandStats {
        self.gate.stats()
    }

    /// Drop the held command: zero torque on every joint until the next accepted command (the
    /// fail-safe of [`crate::CommandWatchdog`]).
    pub fn zero_torque(&mut self) {
        self.torque = [0.0; 16];
    }

    /// The torques currently held (after clamping).
    pub fn held_torque(&self) -> &[f64; 16] {
        &self.torque
    }

    fn bad_qacc_count(&self) -> i32 {
        self.data.warning()[MjtWarning::mjWARN_BADQACC as usize].number
    }

    /// One physics step.
    pub fn step(&mut self) -> Result<(), SimError> {
        self.require_running()?;
        let t = self.data.time();
        {
            let ctrl = self.data.ctrl_mut();
            for (k, &a) in self.ids.hand_act.iter().enumerate() {
                ctrl[a] = self.torque[k];
            }
            ctrl[self.ids.wrist_act] = self.wrist.angle(t);
        }
        self.apply_disturbances(t);
        self.data.step();
        if self.bad_qacc_count() != self.bad_qacc_seen
            || !self.data.qpos().iter().all(|x| x.is_finite())
        {
            self.phase = Lifecycle::Stopped;
            return Err(SimError::Diverged(t));
        }
        self.read_contacts();
        if self.data.time() + 1e-12 >= self.next_tactile {
            self.produce_tactile();
            while self.next_tactile <= self.data.time() + 1e-12 {
                self.next_tactile += 1.0 / TACTILE_RATE_HZ;
            }
        }
        Ok(())
    }

    /// `n` physics steps.
    pub fn step_n(&mut self, n: usize) -> Result<(), SimError> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Step until simulated time has advanced by at least `seconds`.
    pub fn advance(&mut self, seconds: f64) -> Result<(), SimError> {
        let n = (seconds / self.timestep()).round().max(0.0) as usize;
        self.step_n(n)
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.data.time()
    }

    /// MuJoCo's timestep (s).
    pub fn timestep(&self) -> f64 {
        self.data.model_opt().timestep
    }

    /// The scene it simulates.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The hand's kinematic model (from the same MJCF).
    pub fn hand_model(&self) -> &HandModel {
        &self.hand
    }

    /// Start a minimum-jerk wrist move from the current target to `target` (rad, −π/2 = 90°
    /// clockwise) over `duration_s`, starting now.
    pub fn set_wrist_profile(&mut self, target: f64, duration_s: f64) -> Result<(), SimError> {
        if !(target.is_finite()
            && duration_s.is_finite()
            && duration_s >= 0.0
            && target.abs() <= 3.2)
        {
            return Err(SimError::Config(format!(
                "wrist target {target} rad over {duration_s} s"
            )));
        }
        let now = self.data.time();
        self.wrist = WristProfile {
            from: self.wrist.angle(now),
            to: target,
            start: now,
            duration: duration_s,
        };
        Ok(())
    }

    /// The wrist move in progress (or the last one).
    pub fn wrist_profile(&self) -> &WristProfile {
        &self.wrist
    }

    /// Release the weld that holds the object at its start pose (if the scene holds it).
    pub fn release_object(&mut self) -> Result<(), SimError> {
        let ids = self
            .ids
            .object
            .as_ref()
            .ok_or_else(|| SimError::MissingElement("object".into()))?;
        self.data.eq_active_mut()[ids.hold_eq] = false;
        Ok(())
    }

    /// Whether the object is still welded in place.
    pub fn object_held(&self) -> bool {
        self.ids
            .object
            .as_ref()
            .is_some_and(|o| self.data.eq_active()[o.hold_eq])
    }

    /// Direct read access to MuJoCo's data (tests, diagnostics).
    pub fn mujoco(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }
}
