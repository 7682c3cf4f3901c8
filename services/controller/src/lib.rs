#![warn(missing_docs)]
//! handsync-controller: the finger controller of Khadivar & Billard, "Adaptive Fingers
//! Coordination for Robust Grasp and In-Hand Manipulation under Disturbances and Unknown
//! Dynamics" — coupled dynamical systems for finger synchronisation (Section IV, Eq. 3–10),
//! the joint-space adaptive torque controller (Section V, Eq. 11–14, Appendix B, Eq. 23),
//! Algorithm 1, and the Passive-DS baseline (Kronander & Billard 2016). Pure library: no bus.
//!
//! Where the paper is loose, the choices are documented at the item:
//! * ζ is ordered [qᵀ, q̇ᵀ]ᵀ everywhere (Section V-B; Algorithm 1 step 8 prints the reverse).
//! * A_r Hurwitz ("A_r ≻ 0" read as stable), per-joint second order: [`ReferenceModel`].
//! * Eq. 23 made well-posed (minimisation, projected first constraint, w₃): [`QpRegulation`];
//!   the same QP condensed: [`CondensedQpRegulation`].
//! * e = ζ − ζ_r in Eq. 14, S with the joint error in its exponent, ι, κ readout:
//!   [`AdaptiveLaw`].
//! * The service's real-time cycle over plain `Copy` inputs/outputs (no bus): [`ControlLoop`];
//!   the plans it is handed, from the bus or the built-in grasp approach when no plan arrived:
//!   [`PlanFeed`], [`approach_plan`].
//! * The real-time thread, the hand-off-free callback path, their slot I/O: [`RtThread`],
//!   [`CallbackLoop`], [`SlotIo`] (the binary wires them to zenoh).
//! * Passive-DS basis completion and f ≈ 0: [`PassiveDs`], [`damping_basis`].

mod control_loop;
mod coordination;
mod error;
mod finger;
mod hand;
mod joint_control;
mod kinematics;
mod realtime;
mod regulation;
mod telemetry;
mod types;
mod workspace;

pub use control_loop::approach::{
    DEFAULT_APPROACH_DEPTH, SPREAD_KEPT, THUMB_STANDOFF, approach_plan,
};
pub use control_loop::cycle::{ControlLoop, LoopConfig, LoopIo, Trigger};
pub use control_loop::plan_feed::PlanFeed;
pub use control_loop::samples::{
    CommandOut, LoopMode, LoopTelemetry, MAX_WAYPOINTS, ObjectSample, PlanInput, PlanSource,
    StateSample,
};
pub use control_loop::timing::{CycleTiming, JITTER_BUCKETS, JitterHistogram, Watchdog};
pub use coordination::attractor_pair::{AttractorPair, MIN_SEGMENT_LENGTH};
pub use coordination::coupled_ds::{Coordination, CoupledDs, FingerCoordination, FingerRole};
pub use coordination::coupling::coupling_variable;
pub use coordination::intermediate_ds::IntermediateDs;
pub use coordination::sequence::{AttractorSequence, ConvergenceTolerance};
pub use coordination::task_space_ds::TaskSpaceDs;
pub use error::ControllerError;
pub use finger::{
    AdaptiveFinger, AnyFingerController, FingerController, FingerInput, FingerTelemetry, IkPath,
    PassiveDsFinger,
};
pub use hand::{GravityCompensation, HandConfig, HandController, NoGravity, StepReport};
pub use joint_control::adaptive_law::{
    AUTHORS_ACTIVATION_PEAK, AUTHORS_DEAD_ZONE, AUTHORS_ERROR_CLIP, AdaptationParams,
    AdaptationTelemetry, AdaptiveGains, AdaptiveLaw, PAPER_EPSILON, PAPER_KAPPA_STAR,
};
pub use joint_control::gains_file::{
    GAINS_FORMAT, default_models_dir, gains_from_json, gains_to_json, load_gains, save_gains,
};
pub use joint_control::impedance_regulation::{AdaptationForm, Regulation, fixed_point_norm};
pub use joint_control::lyapunov::{lyapunov_residual, solve_lyapunov};
pub use joint_control::passive_ds::{PassiveDs, PassiveDsParams, damping_basis};
pub use joint_control::reference_model::{
    InputMatrix, ReferenceModel, ReferenceModelParams, StateMatrix,
};
pub use kinematics::{FingerKinematics, HandFinger};
pub use realtime::{
    BusEnds, CallbackLoop, RtThread, SlotIo, ThreadSetup, TryExclusive, configure_current_thread,
    instant_ns, loop_slots, now_ns, sleep_until,
};
pub use regulation::pinv::{DEFAULT_POSTURE_GAIN, DampedLeastSquares};
pub use regulation::qp::{QpRegulation, QpWeights};
pub use regulation::qp_condensed::CondensedQpRegulation;
pub use regulation::{RegulationInput, RegulationOutput, RegulationStatus};
pub use telemetry::HandTelemetry;
pub use types::{
    FINGERS, FingerJacobian, HAND_JOINTS, JOINTS_PER_FINGER, JointLimits, JointState, JointVector,
    STATE_DIM, TaskVector, joint_state,
};
pub use workspace::{FingerWorkspace, HandWorkspace, WORKSPACE_CLAMP, WORKSPACE_MARGIN};
