//! Fixed-size `Copy` values that cross from the bus side to the real-time loop and back.

use crate::coordination::coupled_ds::FingerRole;
use crate::coordination::sequence::check_z_desired;
use crate::error::{ControllerError, ensure_finite};
use crate::telemetry::HandTelemetry;
use crate::types::{FINGERS, HAND_JOINTS};

/// Largest number of hand-wide attractors x⁽⁰⁾ … x⁽ᴹ⁾ a plan may carry (M + 1).
pub const MAX_WAYPOINTS: usize = 8;

/// One joint state as the loop sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateSample {
    /// q, rad, finger-major.
    pub q: [f64; HAND_JOINTS],
    /// q̇, rad/s.
    pub qd: [f64; HAND_JOINTS],
    /// The producer's header.sequence (0: no state received yet).
    pub sequence: u64,
    /// The producer's stamp (sim or wall clock), ns; 0 when unknown.
    pub stamp_ns: u64,
    /// When it arrived, on the loop's monotonic clock, ns.
    pub arrival_ns: u64,
}

impl StateSample {
    /// "No state yet".
    pub const NONE: StateSample = StateSample {
        q: [0.0; HAND_JOINTS],
        qd: [0.0; HAND_JOINTS],
        sequence: 0,
        stamp_ns: 0,
        arrival_ns: 0,
    };

    /// From the message's vectors: rejects wrong sizes, NaN/inf and sequence 0.
    pub fn new(
        q: &[f64],
        qd: &[f64],
        sequence: u64,
        stamp_ns: u64,
        arrival_ns: u64,
    ) -> Result<Self, ControllerError> {
        for (v, what) in [(q, "joint positions"), (qd, "joint velocities")] {
            if v.len() != HAND_JOINTS {
                return Err(ControllerError::WrongSize {
                    what,
                    expected: HAND_JOINTS,
                    got: v.len(),
                });
            }
            ensure_finite(v, what)?;
        }
        if sequence == 0 {
            return Err(ControllerError::InvalidParameter {
                name: "sequence",
                reason: "joint state sequence numbers start at 1",
            });
        }
        let mut s = Self::NONE;
        s.q.copy_from_slice(q);
        s.qd.copy_from_slice(qd);
        s.sequence = sequence;
        s.stamp_ns = stamp_ns;
        s.arrival_ns = arrival_ns;
        Ok(s)
    }

    /// Whether a state was ever received.
    pub fn is_some(&self) -> bool {
        self.sequence != 0
    }
}

/// The object's position in the palm frame (for the built-in approach, [`crate::PlanFeed`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObjectSample {
    /// Position, m, palm frame.
    pub position: [f64; 3],
    /// False until an object state arrived.
    pub valid: bool,
}

/// A plan (grasp plan or task goal) converted on the bus side into fixed-size data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanInput {
    /// Changes with every new plan (the loop applies a generation once).
    pub generation: u64,
    /// Hand-wide attractors x⁽⁰⁾ … x⁽ᴹ⁾ (`count` of them), per finger, palm frame, m.
    pub waypoints: [[[f64; 3]; FINGERS]; MAX_WAYPOINTS],
    /// Number of valid waypoints (2 ..= MAX_WAYPOINTS; 0 = no plan).
    pub count: usize,
    /// Per finger.
    pub roles: [FingerRole; FINGERS],
    /// z^d ∈ [0, 1] (Eq. 3: z^d = 0 means x^d = x⁽ᵐ⁺¹⁾).
    pub z_desired: f64,
    /// Fingers this plan leaves out ([`FingerRole::Inactive`]) approach the object again,
    /// uncoupled (the built-in approach's pair from where they are), instead of going limp: a
    /// grasp plan lists only the fingers in contact, and a finger still approaching (or one
    /// that lost its contact) must go back to the object.
    pub keep_absent: bool,
    /// Where it came from (the loop reports it in [`LoopTelemetry::plan_source`]).
    pub source: PlanSource,
}

impl PlanInput {
    /// "No plan".
    pub const NONE: PlanInput = PlanInput {
        generation: 0,
        waypoints: [[[0.0; 3]; FINGERS]; MAX_WAYPOINTS],
        count: 0,
        roles: [FingerRole::Coupled; FINGERS],
        z_desired: 0.0,
        keep_absent: false,
        source: PlanSource::None,
    };

    /// A validated plan: 2 ..= MAX_WAYPOINTS finite waypoints, z^d ∈ [0, 1], generation ≥ 1.
    pub fn new(
        generation: u64,
        waypoints: &[[[f64; 3]; FINGERS]],
        roles: [FingerRole; FINGERS],
        z_desired: f64,
    ) -> Result<Self, ControllerError> {
        if !(2..=MAX_WAYPOINTS).contains(&waypoints.len()) {
            return Err(ControllerError::InvalidParameter {
                name: "waypoints",
                reason: "a plan needs 2 to MAX_WAYPOINTS hand-wide attractors",
            });
        }
        check_z_desired(z_desired)?;
        if generation == 0 {
            return Err(ControllerError::InvalidParameter {
                name: "generation",
                reason: "0 means no plan",
            });
        }
        let mut p = Self::NONE;
        for (dst, src) in p.waypoints.iter_mut().zip(waypoints) {
            for (d, s) in dst.iter_mut().zip(src) {
                ensure_finite(s, "attractor")?;
                *d = *s;
            }
        }
        p.count = waypoints.len();
        p.roles = roles;
        p.z_desired = z_desired;
        p.generation = generation;
        p.source = PlanSource::Bus;
        Ok(p)
    }

    /// The same plan with [`PlanInput::keep_absent`] set.
    pub fn keeping_absent_fingers(mut self) -> Self {
        self.keep_absent = true;
        self
    }

    /// Whether this holds a plan.
    pub fn is_some(&self) -> bool {
        self.count >= 2 && self.generation != 0
    }
}

/// What the loop is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LoopMode {
    /// No joint state ever (or no plan and no object yet): zero torque.
    #[default]
    Idle,
    /// The controller's law is in force.
    Active,
    /// Damping only (τ = −c q̇): the joint state went stale or the controller refused a step.
    SafeStop,
}

/// The command the loop hands to the publisher thread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandOut {
    /// N·m, clamped to the model's limits.
    pub torque: [f64; HAND_JOINTS],
    /// The joint state's sequence this answers (0 before any state).
    pub state_sequence: u64,
    /// Mode of the cycle that produced it.
    pub mode: LoopMode,
    /// The loop's cycle counter when written.
    pub cycle: u64,
}

impl CommandOut {
    /// Zero torque, nothing answered.
    pub const IDLE: CommandOut = CommandOut {
        torque: [0.0; HAND_JOINTS],
        state_sequence: 0,
        mode: LoopMode::Idle,
        cycle: 0,
    };
}

/// Where the active plan came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlanSource {
    /// None yet.
    #[default]
    None,
    /// The built-in grasp approach (see [`crate::approach_plan`]).
    BuiltInApproach,
    /// A plan from the bus (grasp plan or task goal).
    Bus,
}

/// Everything the telemetry publisher reads, written by the loop after every cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopTelemetry {
    /// The hand controller's telemetry of the last stepped cycle.
    pub hand: HandTelemetry,
    /// z^d of the active plan.
    pub z_desired: f64,
    /// The torques last commanded.
    pub torque: [f64; HAND_JOINTS],
    /// Mode of the last cycle.
    pub mode: LoopMode,
    /// Compute time of the last cycle, ns.
    pub loop_time_ns: u64,
    /// |actual − nominal period| of the last cycle, ns.
    pub period_jitter_ns: u64,
    /// Cycles that ended after their deadline (release + one period).
    pub deadline_misses: u64,
    /// Cycles run.
    pub cycles: u64,
    /// Cycles in which the controller stepped.
    pub steps: u64,
    /// Transitions into SAFE_STOP because the joint state went stale.
    pub stale_events: u64,
    /// Controller steps refused (invalid input or non-finite output).
    pub step_errors: u64,
    /// Plans refused when applied.
    pub rejected_plans: u64,
    /// Torques the output check had to clamp (should stay 0: the library clamps already).
    pub output_clamps: u64,
    /// Where the plan came from.
    pub plan_source: PlanSource,
    /// The joint state sequence last answered.
    pub state_sequence: u64,
    /// The stamp of the joint state last answered (the hand's clock), ns.
    pub state_stamp_ns: u64,
    /// The active plan's finger roles.
    pub roles: [FingerRole; FINGERS],
}

impl Default for LoopTelemetry {
    fn default() -> Self {
        Self {
            hand: HandTelemetry::default(),
            z_desired: 0.0,
            torque: [0.0; HAND_JOINTS],
            mode: LoopMode::Idle,
            loop_time_ns: 0,
            period_jitter_ns: 0,
            deadline_misses: 0,
            cycles: 0,
            steps: 0,
            stale_events: 0,
            step_errors: 0,
            rejected_plans: 0,
            output_clamps: 0,
            plan_source: PlanSource::None,
            state_sequence: 0,
            state_stamp_ns: 0,
            roles: [FingerRole::Coupled; FINGERS],
        }
    }
}
