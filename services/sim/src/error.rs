//! Errors of the plant library.

use thiserror::Error;

/// Why a scene, a plant call or a command failed.
#[derive(Debug, Error)]
pub enum SimError {
    /// The scene names an object there is none of.
    #[error("unknown scene object `{0}` (expected hand, cuboid, baseball, tumbler, ring or glass)")]
    UnknownObject(String),
    /// MuJoCo refused the generated MJCF.
    #[error("MuJoCo could not compile the scene: {0}")]
    Compile(String),
    /// MuJoCo could not allocate `mjData`.
    #[error("MuJoCo could not allocate the simulation data: {0}")]
    Data(String),
    /// A body, joint, site or actuator the plant needs is absent.
    #[error("the scene has no `{0}`")]
    MissingElement(String),
    /// A scene or plant setting is out of range.
    #[error("invalid scene configuration: {0}")]
    Config(String),
    /// A call made in the wrong lifecycle phase.
    #[error("plant is {actual}, the call needs it {expected}")]
    Lifecycle {
        /// The phase the call needs.
        expected: &'static str,
        /// The phase the plant is in.
        actual: &'static str,
    },
    /// A torque command was rejected.
    #[error(transparent)]
    Command(#[from] CommandError),
    /// A disturbance request is out of range.
    #[error("invalid disturbance: {0}")]
    Disturbance(String),
    /// The state became non-finite at this simulated time (s).
    #[error("the simulation diverged (non-finite state) at t = {0} s")]
    Diverged(f64),
    /// The hand model could not be read.
    #[error("hand model: {0}")]
    Hand(#[from] handsync_hand::HandError),
}

/// Why a torque command was rejected (each is counted by the plant).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CommandError {
    /// Not 16 values.
    #[error("torque command has {0} values, expected 16")]
    WrongLength(usize),
    /// A value is NaN or infinite.
    #[error("torque command value {index} is not finite ({value})")]
    NonFinite {
        /// The joint.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A duplicate, overtaken or replayed command of this session.
    #[error("command sequence {seq} is not newer than the last accepted {last}")]
    Stale {
        /// Its sequence number.
        seq: u64,
        /// The last accepted command's.
        last: u64,
    },
    /// A command of an older session (a replay).
    #[error(
        "command stamped {stamp_ns} ns, before the current session started at {session_start_ns} ns (a replay)"
    )]
    OldSession {
        /// Its stamp (ns).
        stamp_ns: u64,
        /// When the current session started (ns).
        session_start_ns: u64,
    },
}
