//! Command-line flags of `handsync-sim` and their validation into a [`LoopConfig`].

use anyhow::{Result, bail};
use handsync_sim::{DEFAULT_IMPRATIO, DEFAULT_TIMESTEP, GravityPose, SceneConfig};
use std::time::Duration;

/// How simulated time advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Stepping {
    /// Wall-clock loop at --rate-hz, zero-order hold of the last command.
    Realtime,
    /// One control period per answered joint state (or per --lockstep-timeout-ms).
    Lockstep,
}

/// A kinematic demonstration instead of the controller (services/sim/src/teacher).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TeacherArg {
    /// Finger gaiting: the cuboid rolled about its long axis (Section VII-D).
    Rolling,
}

/// Gravity pose of Fig 9: gravity along the palm's x, y or z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GravityArg {
    X,
    Y,
    Z,
}

/// handsync-sim: the MuJoCo plant (Allegro left hand on a wrist, with an object) on the bus.
#[derive(Debug, clap::Parser)]
#[command(name = "handsync-sim", version, about)]
pub struct Args {
    #[command(flatten)]
    pub bus: handsync_bus::cli::BusArgs,
    #[command(flatten)]
    pub metrics: handsync_bus::cli::MetricsArgs,
    /// Scene: hand (no object), cuboid, baseball, tumbler, ring or glass.
    #[arg(long, default_value = "cuboid")]
    pub scene: String,
    /// Gravity along the palm's x, y or z axis (Fig 9).
    #[arg(long, value_enum, default_value = "z")]
    pub gravity: GravityArg,
    /// realtime or lockstep (named --stepping because --mode is the bus's zenoh mode).
    #[arg(long, value_enum, default_value = "realtime")]
    pub stepping: Stepping,
    /// Control rate: joint state published and a command read once per period (Hz). The
    /// physics step is 1 ms, so the rate must divide 1000.
    #[arg(long, default_value_t = 1000.0)]
    pub rate_hz: f64,
    /// Lockstep: how long to wait for the command answering a state before stepping anyway
    /// with the last accepted command held (ms).
    #[arg(long, default_value_t = 20)]
    pub lockstep_timeout_ms: u64,
    /// The plant's fail-safe: when no valid torque command arrived for this long (ms; wall
    /// clock in realtime, simulated time in lockstep), zero torque on every joint until the
    /// next valid one. Default 5 ms = 5 periods at 1 kHz.
    #[arg(
        long = "command-timeout-ms",
        visible_alias = "command-timeout",
        env = "HANDSYNC_SIM_COMMAND_TIMEOUT_MS",
        default_value_t = 5.0
    )]
    pub command_timeout_ms: f64,
    /// The only header source whose torque commands drive the hand (`<service>/<instance>`;
    /// the controller's default is controller/main). Commands from any other source are
    /// dropped and counted (`foreign` in health).
    #[arg(
        long,
        env = "HANDSYNC_SIM_CONTROLLER_SOURCE",
        default_value = "controller/main"
    )]
    pub controller_source: String,
    /// Stop (exit 0) after this many seconds of SIMULATED time.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Object pose rate (Hz of simulated time).
    #[arg(long, default_value_t = 250.0)]
    pub object_rate_hz: f64,
    /// Ground-truth contact rate (Hz of simulated time).
    #[arg(long, default_value_t = 60.0)]
    pub contact_rate_hz: f64,
    /// Release the object this many simulated seconds after the first accepted ACTIVE command
    /// (the scene holds it welded in place until then, as if handed over; IDLE or SAFE_STOP
    /// commands, a controller not yet driving the hand, do not start the count). 3 s lets the
    /// controller's built-in approach close the fingers and the grasp service plan a
    /// force-closure grasp first (≈ 2 s in the cuboid demo); with 1 s the cuboid slid off the
    /// thumb before it was opposed.
    #[arg(long, default_value_t = 3.0)]
    pub release_after: f64,
    /// After --release-after, keep holding the object until every fingertip touches it (as a
    /// person handing it over lets go once the hand has closed), for at most this many
    /// simulated seconds; 0 releases at --release-after whatever the fingers do.
    #[arg(long, default_value_t = 5.0)]
    pub grip_wait: f64,
    /// The object's start position in the palm frame (m, three numbers: x out of the palm,
    /// y across the fingers, z along them); default: the scene's (e.g. the cuboid at
    /// 0.055 0 0.035). Its orientation stays the scene's.
    #[arg(long, num_args = 3, value_names = ["X", "Y", "Z"], allow_negative_numbers = true)]
    pub object_position: Option<Vec<f64>>,
    /// Move the object's start position by this much (m, palm axes) from the scene's (or
    /// from --object-position), e.g. a replicate's hand-over a few mm off.
    #[arg(long, num_args = 3, value_names = ["DX", "DY", "DZ"], allow_negative_numbers = true)]
    pub object_offset: Option<Vec<f64>>,
    /// Turn the object's start orientation by this rotation vector (degrees, palm axes) on top
    /// of the scene's, e.g. `0 0 3` turns it 3° about the palm's z.
    #[arg(long, num_args = 3, value_names = ["RX", "RY", "RZ"], allow_negative_numbers = true)]
    pub object_rotation: Option<Vec<f64>>,
    /// Every mass and inertia of the object times this (0.5..=2; 1: the documented object),
    /// as a replicate's real object differs from the nominal one.
    #[arg(long, default_value_t = 1.0)]
    pub mass_scale: f64,
    /// MuJoCo's impratio, friction-to-normal constraint impedance ratio (elliptic cones,
    /// 1..=100): above 1 the soft friction constraints hold a grasped object with less slip.
    #[arg(long, default_value_t = DEFAULT_IMPRATIO)]
    pub impratio: f64,
    /// Never release the object.
    #[arg(long)]
    pub hold_object: bool,
    /// Hold the hand in its start configuration, at rest, until the first ACTIVE command (as
    /// a hand's own position servo holds it until the torque controller takes over), instead
    /// of letting it fall under gravity while no controller drives it: every trial then starts
    /// from the same configuration however long the controller took to get its first plan.
    #[arg(long)]
    pub hold_hand: bool,
    /// Seed of the synthetic BioTac noise (and of the teacher's variation).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Demonstration mode: a scripted teacher poses the hand and the object (kinematically,
    /// no torque is applied, commands are ignored) and the sim publishes what it sees, plus
    /// the script's phase on debug/teacher; exits at the end of the script. Realtime only.
    #[arg(long, value_enum)]
    pub teacher: Option<TeacherArg>,
    /// Teacher: rolling tasks in succession (each: contributing, thumb and index updating).
    #[arg(long, default_value_t = 4)]
    pub teacher_tasks: usize,
}

/// Validated settings of the simulation loop.
#[derive(Debug, Clone)]
pub struct LoopConfig {
    pub scene_name: String,
    pub scene: SceneConfig,
    pub stepping: Stepping,
    pub rate_hz: f64,
    /// Physics steps per control period.
    pub steps_per_period: usize,
    pub lockstep_timeout: Duration,
    /// No valid command for this long → zero torque (realtime: wall clock, lockstep: sim time).
    pub command_timeout: Duration,
    /// The header source torque commands are accepted from.
    pub controller_source: String,
    pub duration: Option<f64>,
    pub object_rate_hz: f64,
    pub contact_rate_hz: f64,
    pub release_after: Option<f64>,
    pub grip_wait: f64,
    /// Hold the hand at its start until the first ACTIVE command.
    pub hold_hand: bool,
    pub seed: u64,
    /// Demonstration mode: the teacher's script settings.
    pub teacher: Option<handsync_sim::teacher::ScriptSettings>,
}

fn positive(name: &str, v: f64) -> Result<f64> {
    if !(v.is_finite() && v > 0.0) {
        bail!("--{name} {v} must be a finite number > 0");
    }
    Ok(v)
}

impl Args {
    pub fn loop_config(&self) -> Result<LoopConfig> {
        let mut scene = SceneConfig::named(&self.scene)?;
        scene.gravity = match self.gravity {
            GravityArg::X => GravityPose::X,
            GravityArg::Y => GravityPose::Y,
            GravityArg::Z => GravityPose::Z,
        };
        handsync_sim::check_impratio(self.impratio)
            .map_err(|e| anyhow::anyhow!("--impratio: {e}"))?;
        scene.impratio = self.impratio;
        if let Some(p) = &self.object_position {
            if p.len() != 3 || p.iter().any(|v| !v.is_finite()) {
                bail!("--object-position takes three finite numbers (m, palm frame)");
            }
            let Some(kind) = scene.object else {
                bail!("--object-position: scene {} has no object", self.scene);
            };
            let default = handsync_sim::default_object_pose(kind);
            scene.object_pose_in_palm = Some(nalgebra::Isometry3::from_parts(
                nalgebra::Translation3::new(p[0], p[1], p[2]),
                default.rotation,
            ));
        }
        if let Some(d) = &self.object_offset {
            if d.len() != 3 || d.iter().any(|v| !v.is_finite() || v.abs() > 0.05) {
                bail!("--object-offset takes three finite numbers within ±0.05 (m, palm frame)");
            }
            let Some(kind) = scene.object else {
                bail!("--object-offset: scene {} has no object", self.scene);
            };
            let mut pose = scene
                .object_pose_in_palm
                .unwrap_or_else(|| handsync_sim::default_object_pose(kind));
            pose.translation.vector += nalgebra::Vector3::new(d[0], d[1], d[2]);
            scene.object_pose_in_palm = Some(pose);
        }
        if let Some(r) = &self.object_rotation {
            if r.len() != 3 || r.iter().any(|v| !v.is_finite()) {
                bail!("--object-rotation takes three finite numbers (degrees, palm axes)");
            }
            let Some(kind) = scene.object else {
                bail!("--object-rotation: scene {} has no object", self.scene);
            };
            let base = scene
                .object_pose_in_palm
                .unwrap_or_else(|| handsync_sim::default_object_pose(kind));
            let turn = nalgebra::UnitQuaternion::from_scaled_axis(nalgebra::Vector3::new(
                r[0].to_radians(),
                r[1].to_radians(),
                r[2].to_radians(),
            ));
            scene.object_pose_in_palm = Some(nalgebra::Isometry3::from_parts(
                base.translation,
                turn * base.rotation,
            ));
        }
        if !(self.mass_scale.is_finite() && (0.5..=2.0).contains(&self.mass_scale)) {
            bail!("--mass-scale {} must be within 0.5..=2", self.mass_scale);
        }
        scene.mass_scale = self.mass_scale;
        let rate_hz = positive("rate-hz", self.rate_hz)?;
        let ratio = 1.0 / (rate_hz * DEFAULT_TIMESTEP);
        let steps_per_period = ratio.round();
        if steps_per_period < 1.0 || (ratio - steps_per_period).abs() > 1e-9 {
            bail!(
                "--rate-hz {rate_hz}: the control period must be a whole number of {} ms physics steps",
                DEFAULT_TIMESTEP * 1e3
            );
        }
        if let Some(d) = self.duration {
            positive("duration", d)?;
        }
        let command_timeout_ms = positive("command-timeout-ms", self.command_timeout_ms)?;
        if command_timeout_ms > 1000.0 {
            bail!(
                "--command-timeout-ms {command_timeout_ms} must be at most 1000 (a fail-safe, not a hold)"
            );
        }
        if self.controller_source.is_empty() {
            bail!("--controller-source must name the controller (e.g. controller/main)");
        }
        if self.lockstep_timeout_ms == 0 {
            bail!("--lockstep-timeout-ms must be at least 1");
        }
        let release_after = self.release_after;
        if !(release_after.is_finite() && release_after >= 0.0) {
            bail!("--release-after {release_after} must be a finite number >= 0");
        }
        if !(self.grip_wait.is_finite() && self.grip_wait >= 0.0) {
            bail!(
                "--grip-wait {} must be a finite number >= 0",
                self.grip_wait
            );
        }
        let teacher = match self.teacher {
            None => None,
            Some(TeacherArg::Rolling) => {
                if self.stepping != Stepping::Realtime {
                    bail!("--teacher runs in realtime stepping (no controller answers its states)");
                }
                if !(1..=20).contains(&self.teacher_tasks) {
                    bail!(
                        "--teacher-tasks {} must be within 1..=20",
                        self.teacher_tasks
                    );
                }
                Some(handsync_sim::teacher::ScriptSettings {
                    seed: self.seed,
                    tasks: self.teacher_tasks,
                    ..Default::default()
                })
            }
        };
        Ok(LoopConfig {
            scene_name: self.scene.clone(),
            scene,
            stepping: self.stepping,
            rate_hz,
            steps_per_period: steps_per_period as usize,
            lockstep_timeout: Duration::from_millis(self.lockstep_timeout_ms),
            command_timeout: Duration::from_secs_f64(command_timeout_ms * 1e-3),
            controller_source: self.controller_source.clone(),
            duration: self.duration,
            object_rate_hz: positive("object-rate-hz", self.object_rate_hz)?,
            contact_rate_hz: positive("contact-rate-hz", self.contact_rate_hz)?,
            release_after: (!self.hold_object).then_some(release_after),
            grip_wait: self.grip_wait,
            hold_hand: self.hold_hand,
            seed: self.seed,
            teacher,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn parse(extra: &[&str]) -> Result<LoopConfig> {
        let mut argv = vec!["handsync-sim"];
        argv.extend_from_slice(extra);
        Args::try_parse_from(argv)?.loop_config()
    }

    #[test]
    fn defaults_and_rates() {
        let c = parse(&[]).expect("defaults");
        assert_eq!(c.scene_name, "cuboid");
        assert_eq!(c.stepping, Stepping::Realtime);
        assert_eq!(c.steps_per_period, 1);
        assert_eq!(c.release_after, Some(3.0));
        assert_eq!(c.grip_wait, 5.0);
        assert_eq!(c.command_timeout, Duration::from_millis(5));
        assert_eq!(c.controller_source, "controller/main");
        let t = parse(&["--command-timeout", "2.5"]).expect("alias");
        assert_eq!(t.command_timeout, Duration::from_micros(2500));
        assert_eq!(parse(&["--grip-wait", "0"]).expect("0").grip_wait, 0.0);
        assert_eq!(c.scene.impratio, handsync_sim::DEFAULT_IMPRATIO);
        assert!(c.teacher.is_none());
        let t = parse(&[
            "--teacher",
            "rolling",
            "--seed",
            "3",
            "--teacher-tasks",
            "2",
        ])
        .expect("teacher");
        let script = t.teacher.expect("teacher settings");
        assert_eq!((script.seed, script.tasks), (3, 2));
        assert_eq!(parse(&["--impratio", "1"]).expect("1").scene.impratio, 1.0);
        assert_eq!(c.scene.mass_scale, 1.0);
        let k = parse(&["--mass-scale", "1.1"]).expect("1.1");
        assert_eq!(k.scene.mass_scale, 1.1);
        assert!(parse(&["--mass-scale", "3"]).is_err());
        assert!(parse(&["--object-rotation", "0", "0", "nan"]).is_err());
        let turned = parse(&["--object-rotation", "0", "0", "3"]).expect("turned");
        let pose = turned.scene.object_pose_in_palm.expect("pose set");
        let base = handsync_sim::default_object_pose(handsync_sim::ObjectKind::Cuboid);
        assert!((pose.rotation.angle_to(&base.rotation) - 3f64.to_radians()).abs() < 1e-9);
        assert_eq!(pose.translation, base.translation);
        let moved = parse(&["--object-offset", "0.001", "0", "-0.002"]).expect("offset");
        let p = moved
            .scene
            .object_pose_in_palm
            .expect("pose set")
            .translation
            .vector;
        assert!(
            (p - base.translation.vector - nalgebra::Vector3::new(0.001, 0.0, -0.002)).norm()
                < 1e-12
        );
        assert!(parse(&["--object-offset", "0.1", "0", "0"]).is_err());
        let c = parse(&[
            "--rate-hz",
            "200",
            "--stepping",
            "lockstep",
            "--hold-object",
        ])
        .expect("200 Hz");
        assert_eq!(c.steps_per_period, 5);
        assert_eq!(c.release_after, None);
        assert_eq!(c.stepping, Stepping::Lockstep);
        let c = parse(&["--gravity", "y", "--scene", "hand", "--mode", "client"]).expect("y");
        assert_eq!(c.scene.gravity, GravityPose::Y);
        assert!(c.scene.object.is_none());
        let c = parse(&["--object-position", "0.06", "-0.01", "0.04"]).expect("position");
        let pose = c.scene.object_pose_in_palm.expect("pose set");
        assert_eq!(
            pose.translation.vector,
            nalgebra::Vector3::new(0.06, -0.01, 0.04)
        );
        let default = handsync_sim::default_object_pose(handsync_sim::ObjectKind::Cuboid);
        assert_eq!(pose.rotation, default.rotation);
    }

    #[test]
    fn bad_flags_are_clear_errors() {
        for bad in [
            &["--rate-hz", "300"][..],
            &["--rate-hz", "0"],
            &["--rate-hz", "2000"],
            &["--duration", "-1"],
            &["--scene", "teapot"],
            &["--lockstep-timeout-ms", "0"],
            &["--object-position", "0.05", "nan", "0"],
            &["--scene", "hand", "--object-position", "0.05", "0", "0"],
            &["--release-after", "-0.5"],
            &["--object-rate-hz", "nan"],
            &["--impratio", "0.5"],
            &["--grip-wait", "-1"],
            &["--grip-wait", "nan"],
            &["--impratio", "inf"],
            &["--command-timeout-ms", "0"],
            &["--command-timeout-ms", "nan"],
            &["--command-timeout-ms", "5000"],
            &["--teacher", "rolling", "--stepping", "lockstep"],
            &["--teacher", "rolling", "--teacher-tasks", "0"],
        ] {
            assert!(parse(bad).is_err(), "{bad:?} accepted");
        }
    }
}
