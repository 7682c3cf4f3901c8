//! Scene builder: the hand (models/hand/allegro_left.xml) on a wrist hinge — the paper's KUKA
//! last joint — under a fixed mount, a floor, and optionally one object and a parked pendulum
//! for the Fig 18 disturbance.
//!
//! Frames. The palm body sits in the wrist body exactly as in the hand file (pos 0, quat
//! (0,1,0,1)/√2). The wrist hinge turns about the palm's z axis (the hand's long axis, towards
//! the fingers) through the palm base, palm-frame point (0, 0, −0.095) where the flange is.
//! The mount is oriented so that, at wrist angle 0, world gravity (−z) points along the
//! [`GravityPose`]'s direction in the palm frame (Fig 9's three poses).

use std::fmt::Write;

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::SimError;
use crate::objects::{MassProperties, ObjectKind, object_body_xml, xml_quat, xml_v3};

/// Height of the palm origin above the floor at wrist angle 0 (m).
pub const MOUNT_HEIGHT: f64 = 0.5;
/// Palm-frame point on the wrist axis (the flange at the palm base).
pub const WRIST_PIVOT_IN_PALM: Vector3<f64> = Vector3::new(0.0, 0.0, -0.095);
/// Length of the Fig 18 pendulum's wire (m).
pub const PENDULUM_LENGTH: f64 = 0.10;
/// Default pendulum mass as a fraction of the object's mass (Fig 18: 20 %).
pub const PENDULUM_MASS_FRACTION: f64 = 0.2;
/// Wrist position servo gains (N·m/rad, N·m·s/rad) and reflected inertia (kg·m²).
pub const WRIST_KP: f64 = 200.0;
pub const WRIST_KV: f64 = 20.0;
pub const WRIST_ARMATURE: f64 = 0.5;

/// Direction of gravity in the palm frame at wrist angle 0 (Fig 9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GravityPose {
    /// Gravity along −x of the palm: the palmar side faces up.
    X,
    /// Gravity along −y of the palm: the hand lies on its thumb/index side.
    Y,
    /// Gravity along +z of the palm: the fingers point down.
    Z,
    /// Any direction (palm frame; normalised).
    Direction(Vector3<f64>),
}

impl GravityPose {
    /// Gravity's direction in the palm frame at the start (an error for a zero or non-finite
    /// direction).
    pub fn direction_in_palm(&self) -> Result<Unit<Vector3<f64>>, SimError> {
        let v = match self {
            GravityPose::X => -Vector3::x(),
            GravityPose::Y => -Vector3::y(),
            GravityPose::Z => Vector3::z(),
            GravityPose::Direction(v) => *v,
        };
        Unit::try_new(v, 1e-9)
            .filter(|_| v.iter().all(|x| x.is_finite()))
            .ok_or_else(|| {
                SimError::Config(format!(
                    "gravity direction {v:?} is not a finite non-zero vector"
                ))
            })
    }
}

/// What to build.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneConfig {
    /// `None`: the hand alone.
    pub object: Option<ObjectKind>,
    /// How the hand is mounted with respect to gravity.
    pub gravity: GravityPose,
    /// Physics timestep (s).
    pub timestep: f64,
    /// MuJoCo's `impratio`: the ratio of the friction constraints' impedance to the normal
    /// constraints' (elliptic cones). See [`DEFAULT_IMPRATIO`].
    pub impratio: f64,
    /// Object pose in the palm frame at start; `None`: [`default_object_pose`].
    pub object_pose_in_palm: Option<Isometry3<f64>>,
    /// Hold the object in place (a weld to the world) until [`crate::Plant::release_object`].
    pub hold_object: bool,
    /// Every mass and inertia of the object times this ([`MassProperties::scaled`]); 1: the
    /// documented object.
    pub mass_scale: f64,
    /// Hand configuration at start (16 joints, model order).
    pub initial_hand_q: [f64; 16],
    /// Hand MJCF text; `None`: the embedded `models/hand/allegro_left.xml`.
    pub hand_mjcf: Option<String>,
}

/// Default physics timestep (s): 1 ms, five steps per 200 Hz control period.
pub const DEFAULT_TIMESTEP: f64 = 0.001;

/// Default `impratio`, 10 (MuJoCo's own default is 1). MuJoCo's friction is a soft
/// constraint: at impratio 1 a contact well inside its friction cone still slips at a rate
/// that grows with the force it carries, so a grasped object creeps out of the hand. Values
/// above 1 make the friction constraints harder than the normal ones, "preventing slip without
/// increasing the actual friction coefficient" (MuJoCo's documentation of `impratio`).
/// Measured in the cuboid demo (`handsync demo --duration 25`, 2026-12-15): the held cuboid
/// moved 16–22 mm between t = 5 s and 25 s at impratio 1 (3 runs) and 6–9 mm at 10 (13 of 14
/// runs; the 14th slipped 20 mm at once at t ≈ 22 s).
pub const DEFAULT_IMPRATIO: f64 = 10.0;

/// An open pre-grasp: fingers slightly flexed, thumb opposed.
pub const PREGRASP_Q: [f64; 16] = [
    0.0, 0.3, 0.3, 0.3, // ff
    0.0, 0.3, 0.3, 0.3, // mf
    0.0, 0.3, 0.3, 0.3, // rf
    1.2, 0.3, 0.2, 0.2, // th
];

impl SceneConfig {
    /// Scene by name: `hand` (no object) or an object name (cuboid, baseball, tumbler, ring,
    /// glass); fingers-down gravity pose (Z), object held until released.
    pub fn named(name: &str) -> Result<SceneConfig, SimError> {
        let object = if name == "hand" {
            None
        } else {
            Some(ObjectKind::from_name(name)?)
        };
        Ok(SceneConfig {
            object,
            gravity: GravityPose::Z,
            timestep: DEFAULT_TIMESTEP,
            impratio: DEFAULT_IMPRATIO,
            object_pose_in_palm: None,
            hold_object: object.is_some(),
            mass_scale: 1.0,
            initial_hand_q: PREGRASP_Q,
            hand_mjcf: None,
        })
    }
}

/// Where each object starts in the palm frame: in front of the palmar face, between the
/// fingers and the opposed thumb, its axis along the palm's y (across the fingers); the ring
/// flat against the palm.
pub fn default_object_pose(kind: ObjectKind) -> Isometry3<f64> {
    let across = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
    // The ring lies flat on the palm (its axis along the palm normal x), not threaded on a finger.
    let flat = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
    let (x, y, z, rotation) = match kind {
        ObjectKind::Cuboid => (0.055, 0.0, 0.035, across),
        ObjectKind::Baseball => (0.052, -0.01, 0.03, across),
        ObjectKind::Tumbler => (0.050, 0.0, 0.035, across),
        ObjectKind::Ring => (0.0235, 0.0, 0.04, flat),
        ObjectKind::Glass => (0.050, 0.0, 0.035, across),
    };
    Isometry3::from_parts(Translation3::new(x, y, z), rotation)
}

/// The fixed geometry of the mount and wrist (everything but the hand's own bodies).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountGeometry {
    /// Mount body in the world.
    pub mount: Isometry3<f64>,
    /// Palm body in the wrist body (from the hand file).
    pub palm_in_wrist: Isometry3<f64>,
    /// Wrist hinge point and axis in the wrist (= mount) frame.
    pub pivot: Vector3<f64>,
    /// The wrist hinge's axis (wrist frame).
    pub axis: Unit<Vector3<f64>>,
}

impl MountGeometry {
    /// The mount that gives gravity the `gravity` direction in the palm at the start.
    pub fn new(gravity: &GravityPose) -> Result<MountGeometry, SimError> {
        let palm_in_wrist = Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(0.0, 1.0, 0.0, 1.0)),
        );
        let down_in_wrist = palm_in_wrist.rotation * gravity.direction_in_palm()?.into_inner();
        let rotation = UnitQuaternion::rotation_between(&down_in_wrist, &-Vector3::z())
            .unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
        let palm_origin_world = Vector3::new(0.0, 0.0, MOUNT_HEIGHT);
        let mount = Isometry3::from_parts(Translation3::from(palm_origin_world), rotation);
        let pivot = palm_in_wrist
            .transform_point(&Point3::from(WRIST_PIVOT_IN_PALM))
            .coords;
        let axis = Unit::new_normalize(palm_in_wrist.rotation * Vector3::z());
        Ok(MountGeometry {
            mount,
            palm_in_wrist,
            pivot,
            axis,
        })
    }

    /// Palm pose in the world at wrist angle `theta`.
    pub fn palm_in_world(&self, theta: f64) -> Isometry3<f64> {
        let turn = Translation3::from(self.pivot)
            * Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, theta),
            )
            * Translation3::from(-self.pivot);
        self.mount * turn * self.palm_in_wrist
    }
}

/// A built scene: its MJCF and what the plant needs to know about it.
#[derive(Debug, Clone)]
pub struct Scene {
    /// What was asked for.
    pub config: SceneConfig,
    /// The generated MJCF (hand, mount, object).
    pub mjcf: String,
    /// Where the hand is mounted.
    pub mount: MountGeometry,
    /// The object and its mass properties (`None`: the hand alone).
    pub object: Option<(ObjectKind, MassProperties)>,
    /// Object pose in the world at start.
    pub object_start: Option<Isometry3<f64>>,
}

fn splice_error(what: &str) -> SimError {
    SimError::Config(format!(
        "hand MJCF lacks {what} (see models/hand/allegro_left.xml conventions)"
    ))
}

/// Accepts an `impratio` in [1, 100] (finite); the scene and `handsync-sim --impratio` share it.
pub fn check_impratio(impratio: f64) -> Result<(), SimError> {
    if impratio.is_finite() && (1.0..=100.0).contains(&impratio) {
        Ok(())
    } else {
        Err(SimError::Config(format!(
            "impratio {impratio} outside [1, 100]"
        )))
    }
}

/// Build the scene's MJCF.
pub fn build_scene(config: &SceneConfig) -> Result<Scene, SimError> {
    if !(config.timestep.is_finite() && config.timestep > 0.0 && config.timestep <= 0.01) {
        return Err(SimError::Config(format!(
            "timestep {} s outside (0, 0.01]",
            config.timestep
        )));
    }
    check_impratio(config.impratio)?;
    if config.initial_hand_q.iter().any(|q| !q.is_finite()) {
        return Err(SimError::Config(
            "initial hand configuration is not finite".into(),
        ));
    }
    let mount = MountGeometry::new(&config.gravity)?;
    let hand = config
        .hand_mjcf
        .as_deref()
        .unwrap_or(handsync_hand::ALLEGRO_LEFT_MJCF);

    let open = hand
        .find("<mujoco")
        .ok_or_else(|| splice_error("<mujoco>"))?;
    let open_end = open
        + hand[open..]
            .find('>')
            .ok_or_else(|| splice_error("<mujoco>"))?
        + 1;
    let palm = hand
        .find(r#"<body name="palm""#)
        .ok_or_else(|| splice_error("the palm body"))?;
    let world_end = hand
        .rfind("</worldbody>")
        .ok_or_else(|| splice_error("</worldbody>"))?;
    let palm_end = hand[..world_end]
        .rfind("</body>")
        .ok_or_else(|| splice_error("the palm's </body>"))?
        + "</body>".len();
    let actuator_end = hand
        .rfind("</actuator>")
        .ok_or_else(|| splice_error("</actuator>"))?;
    let mujoco_end = hand
        .rfind("</mujoco>")
        .ok_or_else(|| splice_error("</mujoco>"))?;
    if !(open_end <= palm
        && palm < palm_end
        && palm_end <= world_end
        && world_end < actuator_end
        && actuator_end < mujoco_end)
    {
        return Err(splice_error(
            "the section order compiler/default, worldbody, contact, actuator",
        ));
    }

    let name = config.object.map_or("hand", |k| k.name());
    let mut xml = String::with_capacity(hand.len() + 8192);
    xml.push_str(&hand[..open]);
    let _ = write!(xml, r#"<mujoco model="handsync_{name}">"#);
    let _ = write!(
        xml,
        r#"
  <option timestep="{:.17e}" impratio="{:.17e}" integrator="implicitfast" cone="elliptic" gravity="0 0 -9.81"/>"#,
        config.timestep, config.impratio
    );
    xml.push_str(&hand[open_end..palm]);

    let m = &mount;
    let _ = write!(
        xml,
        r#"<geom name="floor" type="plane" size="1 1 0.05" rgba="0.8 0.8 0.8 1"/>
    <light pos="0 0 1.5" dir="0 0 -1"/>
    <body name="mount" pos="{}" quat="{}">
      <body name="wrist">
        <joint name="wrist" type="hinge" pos="{}" axis="{}" range="-3.2 3.2" armature="{WRIST_ARMATURE}" damping="0.5"/>
        <geom name="flange" type="cylinder" size="0.03 0.01" pos="{}" quat="{}" contype="0" conaffinity="0" mass="0.3" rgba="0.3 0.3 0.3 1"/>
    "#,
        xml_v3(&m.mount.translation.vector),
        xml_quat(&m.mount.rotation),
        xml_v3(&m.pivot),
        xml_v3(&m.axis),
        xml_v3(&(m.pivot - m.axis.into_inner() * 0.01)),
        xml_quat(
            &UnitQuaternion::rotation_between(&Vector3::z(), &m.axis)
                .unwrap_or_else(UnitQuaternion::identity)
        ),
    );
    xml.push_str(&hand[palm..palm_end]);
    xml.push_str("\n      </body>\n    </body>\n");

    let mut object = None;
    let mut object_start = None;
    if let Some(kind) = config.object {
        let props = kind.mass_properties().scaled(config.mass_scale);
        let in_palm = config
            .object_pose_in_palm
            .unwrap_or_else(|| default_object_pose(kind));
        let start = mount.palm_in_world(0.0) * in_palm;
        xml.push_str(&object_body_xml(kind, &props, &start));
        // The Fig 18 pendulum, parked (welded in place, no collisions) until hung.
        let bob = start.translation.vector - Vector3::new(0.0, 0.0, PENDULUM_LENGTH);
        let mass = PENDULUM_MASS_FRACTION * props.total_mass();
        let i = 0.4 * mass * 0.01 * 0.01;
        let _ = write!(
            xml,
            r#"    <body name="pendulum" pos="{}">
      <freejoint name="pendulum"/>
      <inertial pos="0 0 0" mass="{mass:.17e}" diaginertia="{i:.17e} {i:.17e} {i:.17e}"/>
      <geom type="sphere" size="0.01" contype="0" conaffinity="0" mass="0" rgba="0.9 0.1 0.1 1"/>
    </body>
"#,
            xml_v3(&bob)
        );
        object = Some((kind, props));
        object_start = Some(start);
    }
    xml.push_str("  ");
    xml.push_str(&hand[world_end..actuator_end]);
    let _ = write!(
        xml,
        r#"  <position name="wrist" joint="wrist" kp="{WRIST_KP}" kv="{WRIST_KV}" ctrlrange="-3.2 3.2" ctrllimited="true"/>
  "#
    );
    xml.push_str(&hand[actuator_end..mujoco_end]);
    // Joint equalities that hold a finger's joints at a set angle: the "block finger" (Fig 6)
    // disturbance, inactive until used. polycoef[0] is set at run time.
    xml.push_str("<equality>\n");
    let hand_model = handsync_hand::HandModel::from_mjcf_str(hand)?;
    for finger in handsync_hand::Finger::ALL {
        for joint in hand_model.joint_names(finger) {
            let _ = writeln!(
                xml,
                r#"    <joint name="block_{joint}" joint1="{joint}" polycoef="0 0 0 0 0" active="false" solref="0.004 1"/>"#
            );
        }
    }
    if config.object.is_some() {
        let _ = write!(
            xml,
            r#"    <weld name="object_hold" body1="object" active="{}" solref="0.005 1"/>
    <weld name="pendulum_park" body1="pendulum" active="true" solref="0.005 1"/>
    <connect name="pendulum_wire" body1="pendulum" body2="object" anchor="0 0 {PENDULUM_LENGTH}" active="false"/>
"#,
            config.hold_object
        );
    }
    xml.push_str("  </equality>\n");
    xml.push_str(&hand[mujoco_end..]);
    Ok(Scene {
        config: config.clone(),
        mjcf: xml,
        mount,
        object,
        object_start,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gravity_poses_point_world_down_along_the_palm_axis() {
        for (pose, d) in [
            (GravityPose::X, -Vector3::x()),
            (GravityPose::Y, -Vector3::y()),
            (GravityPose::Z, Vector3::z()),
        ] {
            let m = MountGeometry::new(&pose).expect("pose");
            let world = m.palm_in_world(0.0).rotation * d;
            assert!((world + Vector3::z()).norm() < 1e-12, "{pose:?}: {world:?}");
        }
        assert!(MountGeometry::new(&GravityPose::Direction(Vector3::zeros())).is_err());
        assert!(
            MountGeometry::new(&GravityPose::Direction(Vector3::new(f64::NAN, 0.0, 1.0))).is_err()
        );
    }

    #[test]
    fn the_wrist_turns_about_the_palm_long_axis_through_the_flange() {
        let m = MountGeometry::new(&GravityPose::Y).expect("pose");
        let a = m.palm_in_world(0.0);
        let b = m.palm_in_world(-std::f64::consts::FRAC_PI_2);
        // the flange point stays put, the palm z axis stays put
        let pa = a.transform_point(&Point3::from(WRIST_PIVOT_IN_PALM));
        let pb = b.transform_point(&Point3::from(WRIST_PIVOT_IN_PALM));
        assert!((pa - pb).norm() < 1e-12);
        assert!((a.rotation * Vector3::z() - b.rotation * Vector3::z()).norm() < 1e-12);
        // after the quarter turn, gravity is along another palm axis
        let g_palm = b.rotation.inverse() * -Vector3::z();
        assert!(g_palm.y.abs() < 1e-12 && (g_palm.x.abs() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_configs_are_rejected() {
        let mut c = SceneConfig::named("cuboid").expect("cuboid");
        c.timestep = 0.0;
        assert!(build_scene(&c).is_err());
        let mut c = SceneConfig::named("cuboid").expect("cuboid");
        c.initial_hand_q[3] = f64::NAN;
        assert!(build_scene(&c).is_err());
        let mut c = SceneConfig::named("cuboid").expect("cuboid");
        c.hand_mjcf = Some("<mujoco/>".into());
        assert!(build_scene(&c).is_err());
        assert!(SceneConfig::named("teapot").is_err());
        for impratio in [0.5, 101.0, f64::NAN, f64::INFINITY] {
            let mut c = SceneConfig::named("cuboid").expect("cuboid");
            c.impratio = impratio;
            assert!(build_scene(&c).is_err(), "impratio {impratio}");
        }
    }
}
