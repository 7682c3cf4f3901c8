//! One real-time cycle: slot reads (a new plan applied in place) → watchdog → Algorithm 1 step
//! → output check → slot writes → deadline accounting → telemetry write. The cycle only reads
//! plans: where they come from (the bus, the built-in approach) is [`crate::PlanFeed`]'s
//! business. Allocation-free once built (the QP IK path aside:
//! clarabel allocates once per solve, see tests/no_alloc.rs).

use crate::coordination::sequence::AttractorSequence;
use crate::error::ControllerError;
use crate::finger::FingerController;
use crate::hand::{GravityCompensation, HandController};
use crate::kinematics::FingerKinematics;
use crate::types::{FINGERS, HAND_JOINTS, TaskVector};

use super::samples::{
    CommandOut, LoopMode, LoopTelemetry, MAX_WAYPOINTS, PlanInput, PlanSource, StateSample,
};
use super::timing::{CycleTiming, Watchdog};

/// The loop's inputs and outputs: implemented over wait-free slots by the service.
/// Every method is called from the real-time thread and must neither block nor allocate.
pub trait LoopIo {
    /// The latest joint state and whether it is new since the last read.
    fn read_state(&mut self) -> (StateSample, bool);
    /// The latest plan ([`PlanInput::NONE`] when none).
    fn read_plan(&mut self) -> PlanInput;
    /// Hands a command to the publisher.
    fn write_command(&mut self, command: &CommandOut);
    /// Hands telemetry to the telemetry publisher.
    fn write_telemetry(&mut self, telemetry: &LoopTelemetry);
}

/// What releases a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trigger {
    /// A new joint state (the watchdog still runs once per period without one).
    State,
    /// A new joint state, the cycle run in the thread that delivers it (no hand-off; see
    /// `CallbackLoop`). The cycle itself behaves as with [`Trigger::State`].
    Callback,
    /// A fixed-rate timer with absolute deadlines.
    Timer,
}

/// Settings of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopConfig {
    /// Nominal period, ns.
    pub period_ns: u64,
    /// Joint state older than this many periods → SAFE_STOP.
    pub stale_periods: u32,
    /// What releases a cycle.
    pub trigger: Trigger,
}

/// The service's control loop around a [`HandController`].
#[doc(alias = "Algorithm 1")]
pub struct ControlLoop<K, C, G> {
    hand: HandController<K, C, G>,
    config: LoopConfig,
    timing: CycleTiming,
    watchdog: Watchdog,
    mode: LoopMode,
    plan_generation: u64,
    plan_source: PlanSource,
    waypoints: [[TaskVector; FINGERS]; MAX_WAYPOINTS],
    last_stepped_stamp_ns: u64,
    telemetry: LoopTelemetry,
    command: CommandOut,
}

impl<K: FingerKinematics, C: FingerController, G: GravityCompensation> ControlLoop<K, C, G> {
    /// Wraps `hand` (its plan buffer is replaced by one sized for [`MAX_WAYPOINTS`]).
    pub fn new(
        mut hand: HandController<K, C, G>,
        config: LoopConfig,
    ) -> Result<Self, ControllerError> {
        if config.period_ns == 0 {
            return Err(ControllerError::InvalidParameter {
                name: "period",
                reason: "must be > 0",
            });
        }
        // A placeholder plan whose buffer holds the largest plan: later plans are assigned in
        // place without allocating. The loop stays IDLE until a real plan is applied.
        let placeholder: [[TaskVector; FINGERS]; MAX_WAYPOINTS] =
            std::array::from_fn(|k| [TaskVector::new(0.0, 0.0, k as f64 * 0.01); FINGERS]);
        hand.set_plan(AttractorSequence::new(&placeholder, 0.0)?);
        Ok(Self {
            hand,
            timing: CycleTiming::new(config.period_ns),
            watchdog: Watchdog::new(config.period_ns, config.stale_periods),
            config,
            mode: LoopMode::Idle,
            plan_generation: 0,
            plan_source: PlanSource::None,
            waypoints: [[TaskVector::zeros(); FINGERS]; MAX_WAYPOINTS],
            last_stepped_stamp_ns: 0,
            telemetry: LoopTelemetry::default(),
            command: CommandOut::IDLE,
        })
    }

    /// The hand controller (e.g. to save the adaptive gains on stop).
    pub fn hand(&self) -> &HandController<K, C, G> {
        &self.hand
    }

    /// Mutable hand controller (e.g. to load gains before the first cycle).
    pub fn hand_mut(&mut self) -> &mut HandController<K, C, G> {
        &mut self.hand
    }

    /// The settings.
    pub fn config(&self) -> &LoopConfig {
        &self.config
    }

    /// Deadline and jitter accounting (the histogram is read after `stop`).
    pub fn timing(&self) -> &CycleTiming {
        &self.timing
    }

    /// The mode of the last cycle.
    pub fn mode(&self) -> LoopMode {
        self.mode
    }

    /// The last telemetry written.
    pub fn telemetry(&self) -> &LoopTelemetry {
        &self.telemetry
    }

    /// One cycle released at `release_ns` (timer tick, or the state's arrival for the state
    /// trigger; the loop's monotonic clock, read through `clock`).
    pub fn cycle(&mut self, release_ns: u64, clock: &impl Fn() -> u64, io: &mut impl LoopIo) {
        let start = clock();
        let (state, fresh) = io.read_state();
        let plan = io.read_plan();
        if plan.is_some() && plan.generation != self.plan_generation {
            self.apply_plan(&plan);
        }
        let previous = self.mode;
        let mut write = fresh || self.config.trigger == Trigger::Timer;
        let mode = if !state.is_some() {
            write = true;
            self.command.torque = [0.0; HAND_JOINTS];
            LoopMode::Idle
        } else if self.watchdog.is_stale(state.arrival_ns, start) {
            if previous != LoopMode::SafeStop {
                self.telemetry.stale_events += 1;
            }
            write = true;
            // The last q̇ is as stale as the state: no torque can be justified from it.
            self.hand.safe_stop_zero(&mut self.command.torque);
            LoopMode::SafeStop
        } else if self.plan_source == PlanSource::None {
            self.command.torque = [0.0; HAND_JOINTS];
            LoopMode::Idle
        } else {
            let restart = previous != LoopMode::Active || !self.hand.is_running();
            if restart || write {
                write = true;
                self.step(&state, restart)
            } else {
                previous
            }
        };
        self.mode = mode;
        let clamps = self.check_output();
        self.command.state_sequence = state.sequence;
        self.command.mode = mode;
        self.command.cycle = self.telemetry.cycles + 1;
        if write {
            io.write_command(&self.command);
        }
        let end = clock();
        self.timing.record(release_ns, start, end);
        let t = &mut self.telemetry;
        t.hand = *self.hand.telemetry();
        t.z_desired = self.hand.plan().map_or(0.0, |p| p.z_desired());
        t.torque = self.command.torque;
        t.mode = mode;
        t.loop_time_ns = self.timing.last_loop_ns();
        t.period_jitter_ns = self.timing.last_jitter_ns();
        t.deadline_misses = self.timing.deadline_misses();
        t.cycles += 1;
        t.output_clamps += clamps;
        t.plan_source = self.plan_source;
        t.state_sequence = state.sequence;
        t.state_stamp_ns = state.stamp_ns;
        io.write_telemetry(&self.telemetry);
    }

    fn step(&mut self, state: &StateSample, restart: bool) -> LoopMode {
        if restart {
            if self.hand.start(&state.q, &state.qd).is_err() {
                self.telemetry.step_errors += 1;
                self.hand.safe_stop(&state.qd, &mut self.command.torque);
                return LoopMode::SafeStop;
            }
            self.last_stepped_stamp_ns = 0;
        }
        let period = self.config.period_ns as f64 * 1e-9;
        let dt = match self.config.trigger {
            Trigger::Timer => period,
            Trigger::State | Trigger::Callback => {
                let prev = self.last_stepped_stamp_ns;
                let d = state.stamp_ns.saturating_sub(prev);
                if prev != 0 && d > 0 && d <= 20 * self.config.period_ns {
                    d as f64 * 1e-9
                } else {
                    period
                }
            }
        };
        self.last_stepped_stamp_ns = state.stamp_ns;
        self.telemetry.steps += 1;
        match self
            .hand
            .step(&state.q, &state.qd, dt, &mut self.command.torque)
        {
            Ok(_) => LoopMode::Active,
            Err(_) => {
                // The library already wrote the safe-stop torques into `command.torque`.
                self.telemetry.step_errors += 1;
                LoopMode::SafeStop
            }
        }
    }

    /// Second line of defence at the output: clamps to the model's limits, zeroes non-finite.
    fn check_output(&mut self) -> u64 {
        let limits = self.hand.config().torque_limit;
        let mut clamps = 0;
        for (t, lim) in self.command.torque.iter_mut().zip(limits) {
            let v = if t.is_finite() {
                t.clamp(-lim, lim)
            } else {
                0.0
            };
            if v != *t {
                clamps += 1;
                *t = v;
            }
        }
        clamps
    }

    /// Applies `plan` in place (the plan buffer was sized once, in `new`).
    fn apply_plan(&mut self, plan: &PlanInput) {
        self.plan_generation = plan.generation;
        let n = plan.count.min(MAX_WAYPOINTS);
        for k in 0..n {
            for i in 0..FINGERS {
                self.waypoints[k][i] = TaskVector::from(plan.waypoints[k][i]);
            }
        }
        let Some(seq) = self.hand.plan_mut() else {
            self.telemetry.rejected_plans += 1;
            return;
        };
        if seq.assign(&self.waypoints[..n], plan.z_desired).is_err() {
            self.telemetry.rejected_plans += 1;
            return;
        }
        self.hand.set_roles(plan.roles);
        self.telemetry.roles = plan.roles;
        self.plan_source = plan.source;
    }
}
