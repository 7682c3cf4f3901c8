//! handsync-sim: the plant. A MuJoCo 3.17 simulation (through mujoco-rs) of the Allegro left
//! hand on a wrist hinge (the paper's KUKA last joint), with the paper's objects (Fig 10),
//! disturbances (Fig 6, Fig 18), ground-truth contacts and synthetic BioTac frames.
//!
//! The controller never sees this model: the plant's dynamics are the "unknown dynamics" the
//! adaptive controller (Section V) must cope with. No bus here: the zenoh wiring lives in
//! the binary; [`stepping`] holds the lockstep and real-time policies as pure logic.
//!
//! Linking: see `scripts/install-mujoco.sh` and `build.rs` (MUJOCO_DYNAMIC_LINK_DIR).

#![warn(missing_docs)]

mod command;
mod contacts;
mod disturbance;
mod error;
mod hand_over;
mod objects;
mod plant;
mod scene;
pub mod stepping;
pub mod teacher;
mod wrist;

pub use command::{CommandOrder, CommandStats, CommandTimeout, CommandWatchdog, TorqueGate};
pub use contacts::FingertipContact;
pub use disturbance::{
    Disturbance, MAX_DISTURBANCE_DURATION_S, MAX_DISTURBANCE_FORCE_N, MAX_MASS_SHIFT_M,
};
pub use error::{CommandError, SimError};
pub use hand_over::{HandOver, Release};
pub use objects::{GRAVITY, InternalJoint, InternalMass, MassProperties, ObjectKind, Part};
pub use plant::{
    JointState, Lifecycle, ObjectState, Plant, PlantOptions, TACTILE_RATE_HZ, TactileFrame,
};
pub use scene::{
    DEFAULT_IMPRATIO, DEFAULT_TIMESTEP, GravityPose, MOUNT_HEIGHT, MountGeometry, PENDULUM_LENGTH,
    PENDULUM_MASS_FRACTION, PREGRASP_Q, Scene, SceneConfig, WRIST_PIVOT_IN_PALM, build_scene,
    check_impratio, default_object_pose,
};
pub use wrist::{QUARTER_TURN_CLOCKWISE, WristProfile};
