//! handsync-grasp: grasp optimisation of Section VI-A/B of Khadivar & Billard.
//!
//! - [`ContactFrame`]: {n̂, t̂, ô} per contact (Section VI-A6);
//! - [`VirtualFrame`]: the contact-centroid frame of ref. \[47\];
//! - [`grasp_matrix_block`]: the hard-finger grasp matrix through that frame (Section VI-A4);
//! - [`Friction`], [`FrictionPyramid`]: μ = μ_n − tan(ε_nm) and the friction-cone matrix F
//!   (Section VI-A5);
//! - [`ForceClosureSolver`], [`solve_force_closure`]: the force-closure LP of Eq. 15 with
//!   clarabel, planar or spatial, returning an explicit [`GraspOutcome`];
//! - [`grasp_attractor`], [`manipulation_attractor`]: Eq. 16 and Eq. 17;
//! - [`ObjectShape`]: contact frames from the object's known shape, its pose and the hand's
//!   forward kinematics (the contact source of Section VII-D3);
//! - [`GraspPlanner`]: the service's re-solve step (contact observations → problem → LP updated
//!   in place → attractors);
//! - [`PlanStream`]: one re-solve of the service's plan stream from the latest per-finger
//!   inputs (which fingers form the grasp, the COM, ζ̇_o^d of Eq. 17, x⁽¹⁾ anchors, detached
//!   fingers).
//!
//! No bus here: the service binary wraps this library.

#![warn(missing_docs)]

mod anchors;
mod attractor;
mod contact_frame;
mod error;
mod friction;
mod grasp_matrix;
mod lp;
mod outcome;
mod planner;
mod problem;
mod shape_contact;
mod solver;
mod stream;
mod virtual_frame;

pub use anchors::{ANCHOR_SLIP, Anchors};
pub use attractor::{ObjectTwist, Stiffness, grasp_attractor, manipulation_attractor};
pub use contact_frame::{ContactFrame, FRAME_TOLERANCE};
pub use error::GraspError;
pub use friction::{Friction, FrictionPyramid, TABLE_IV_NORMAL_ERROR_DEG};
pub use grasp_matrix::{grasp_matrix_block, planar_grasp_matrix_block, skew};
pub use outcome::{GraspOutcome, GraspSolution, NoForceClosureReason, SolveTiming, SolverStatus};
pub use planner::{
    ContactObservation, ContactPlan, DesiredObjectVelocity, GraspPlanner, ModelChoice,
    PLANAR_MAX_OUT_OF_PLANE_COS, PlanOutput, PlannerConfig,
};
pub use problem::{
    DEFAULT_MIN_CONTACT_SEPARATION, GraspProblem, GraspProblemBuilder, MAX_CONTACTS, MotionModel,
};
pub use shape_contact::{ObjectShape, ShapeContact};
pub use solver::{ForceClosureSolver, SolverOptions, SolverReuse, solve_force_closure};
pub use stream::{
    ContactReading, ContactSample, DetachedPlan, FingerRole, GoalSample, MissingPoint,
    ObjectSample, PlanStream, Replan, StreamConfig, StreamInputs, StreamPlan, StreamTime,
    desired_velocity,
};
pub use virtual_frame::VirtualFrame;
