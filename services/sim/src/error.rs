//! Errors of the plant library.

use thiserror::Error;

/// Why a scene, a plant call or a command failed.
#[derive(Debug, Error)]
pub enum SimError {
    #[error("unknown scene object `{0}` (expected hand, cuboid, baseball, tumbler, ring or glass)")]
    UnknownObject(String),
    #[error("MuJoCo could not compile the scene: {0}")]
    Compile(String),
    #[error("MuJoCo could not allocate the simulation data: {0}")]
    Data(String),
    #[error("the scene has no `{0}`")]
    MissingElement(String),
    #[error("invalid scene configuration: {0}")]
    Config(String),
    #[error("plant is {actual}, the call needs it {expected}")]
    Lifecycle {
        expected: &'static str,
        actual: &'static str,
    },
    #[error(transparent)]
    Command(#[from] CommandError),
    #[error("invalid disturbance: {0}")]
    Disturbance(String),
    #[error("the simulation diverged (non-finite state) at t = {0} s")]
    Diverged(f64),
    #[error("hand model: {0}")]
    Hand(#[from] handsync_hand::HandError),
}

/// Why a torque command was rejected (each is counted by the plant).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CommandError {
    #[error("torque command has {0} values, expected 16")]
    WrongLength(usize),
    #[error("torque command value {index} is not finite ({value})")]
    NonFinite { index: usize, value: f64 },
    #[error("command sequence {seq} is not newer than the last accepted {last}")]
    Stale { seq: u64, last: u64 },
    #[error(
        "command stamped {stamp_ns} ns, before the current session started at {session_start_ns} ns (a replay)"
    )]
    OldSession {
        stamp_ns: u64,
        session_start_ns: u64,
    },
}
