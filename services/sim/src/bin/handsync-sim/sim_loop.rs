//! The simulation thread: a dedicated OS thread (not a tokio task) that owns the plant, steps
//! it in lockstep or real time, applies what arrived from the bus and publishes what it sees.

use crate::args::{LoopConfig, Stepping};
use crate::convert::{DisturbanceRequest, disturbance};
use crate::counters::{BurstLog, Counters, add};
use crate::outputs::Outputs;
use handsync_bus::SlotReader;
use handsync_proto::v1 as pb;
use handsync_sim::stepping::{Lockstep, RealTime, SimSchedule, StepDecision};
use handsync_sim::teacher::{RollingTeacher, TeacherFrame};
use handsync_sim::{CommandError, CommandOrder, CommandWatchdog, Plant, SimError};
use handsync_sim::{HandOver, Release};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::thread::Thread;
use std::time::{Duration, Instant};
use tokio::sync::mpsc::Receiver;

/// The latest torque command, as plain data for the wait-free slot.
#[derive(Debug, Clone, Copy)]
pub struct CommandSlot {
    pub torque: [f64; 16],
    /// The command's own header sequence and stamp (freshness: `handsync_sim::CommandOrder`).
    pub sequence: u64,
    pub stamp_ns: u64,
    /// The JointState sequence it answers (lockstep).
    pub state_sequence: u64,
    /// The controller said ACTIVE (not IDLE or SAFE_STOP): it is driving the hand.
    pub active: bool,
    /// When the bus subscriber received it (the fail-safe's clock in realtime).
    pub arrived: Option<Instant>,
}

impl CommandSlot {
    pub const EMPTY: CommandSlot = CommandSlot {
        torque: [0.0; 16],
        sequence: 0,
        stamp_ns: 0,
        state_sequence: 0,
        active: false,
        arrived: None,
    };

    /// From a TorqueCommand the bus subscriber already validated (16 finite values) and
    /// found to come from the configured controller source.
    pub fn from_message(m: &pb::TorqueCommand) -> Option<CommandSlot> {
        let torque: [f64; 16] = m.torque.as_slice().try_into().ok()?;
        let header = m.header.as_ref();
        Some(CommandSlot {
            torque,
            sequence: header.map_or(0, |h| h.sequence),
            stamp_ns: header.map_or(0, |h| h.stamp_ns),
            state_sequence: m.state_sequence,
            active: m.mode == pb::ControlMode::Active as i32,
            arrived: Some(Instant::now()),
        })
    }
}

/// Inputs from the bus.
pub struct Inputs {
    pub commands: SlotReader<CommandSlot>,
    /// The sim thread registers itself here; the command subscriber unparks it (lockstep).
    pub waker: Arc<OnceLock<Thread>>,
    pub disturbances: Receiver<(String, pb::Disturbance)>,
    pub wrist: Receiver<(String, pb::WristProfile)>,
}

/// Most real-time periods run back to back when the loop is late; the rest are dropped.
const MAX_CATCH_UP: u64 = 10;

pub struct SimLoop {
    cfg: LoopConfig,
    plant: Plant,
    out: Outputs,
    inputs: Inputs,
    counters: Arc<Counters>,
    stop: Arc<AtomicBool>,
    object_due: SimSchedule,
    contact_due: SimSchedule,
    hand_over: Option<HandOver>,
    commanded: bool,
    /// The fail-safe: no valid command for `--command-timeout-ms` → zero torque.
    watchdog: CommandWatchdog,
    /// Wall-clock origin of the realtime schedule (the realtime fail-safe's clock).
    origin: Instant,
    reject_log: BurstLog,
    request_log: BurstLog,
    timeout_log: BurstLog,
    /// Demonstration mode: the teacher poses the plant; commands are not read.
    teacher: Option<RollingTeacher>,
    teacher_frame: Option<TeacherFrame>,
}

impl SimLoop {
    pub fn new(
        cfg: LoopConfig,
        plant: Plant,
        out: Outputs,
        inputs: Inputs,
        counters: Arc<Counters>,
        stop: Arc<AtomicBool>,
        teacher: Option<RollingTeacher>,
    ) -> Result<SimLoop, SimError> {
        let bad_rate = |what: &str| SimError::Config(format!("{what} rate must be > 0"));
        let watchdog = CommandWatchdog::new(cfg.command_timeout)?;
        Ok(SimLoop {
            object_due: SimSchedule::new(cfg.object_rate_hz, true)
                .ok_or_else(|| bad_rate("object"))?,
            contact_due: SimSchedule::new(cfg.contact_rate_hz, true)
                .ok_or_else(|| bad_rate("contact"))?,
            cfg,
            plant,
            out,
            inputs,
            counters,
            stop,
            hand_over: None,
            commanded: false,
            watchdog,
            origin: Instant::now(),
            reject_log: BurstLog::new("torque command rejected"),
            request_log: BurstLog::new("sim request rejected"),
            timeout_log: BurstLog::new("command timeout"),
            teacher,
            teacher_frame: None,
        })
    }

    /// Runs until the stop flag or `--duration` of simulated time.
    pub fn run(mut self) -> Result<(), SimError> {
        let _ = self.inputs.waker.set(std::thread::current());
        self.plant.start()?;
        self.origin = Instant::now();
        self.publish_sensors();
        match self.cfg.stepping {
            Stepping::Lockstep => self.run_lockstep(),
            Stepping::Realtime => self.run_realtime(),
        }
    }

    fn finished(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
            || self
                .cfg
                .duration
                .is_some_and(|d| self.plant.time() >= d - 1e-9)
    }

    /// Lockstep: publish state k, wait (bounded) for the command with state_sequence == k,
    /// then run one control period. On timeout the last accepted command is held (zero torque
    /// before the first).
    fn run_lockstep(&mut self) -> Result<(), SimError> {
        let origin = self.origin;
        let mut lock = Lockstep::new(self.cfg.lockstep_timeout);
        while !self.finished() {
            let k = self.out.joint_state(&self.plant, &self.counters);
            lock.state_published(k, origin.elapsed());
            let mut admitted = false;
            loop {
                let (cmd, fresh) = self.inputs.commands.read();
                if fresh {
                    match lock.awaiting() {
                        Some(k) if cmd.state_sequence == k => {
                            if self.admit(&cmd) {
                                admitted = true;
                                lock.command_received(k);
                            }
                        }
                        _ => {
                            lock.command_received(cmd.state_sequence);
                        }
                    }
                }
                match lock.poll(origin.elapsed()) {
                    StepDecision::Step | StepDecision::StepAfterTimeout => break,
                    StepDecision::Wait => {
                        if self.stop.load(Ordering::Relaxed) {
                            return Ok(());
                        }
                        let left = lock
                            .deadline()
                            .map_or(Duration::ZERO, |d| d.saturating_sub(origin.elapsed()));
                        std::thread::park_timeout(left);
                    }
                }
            }
            self.counters
                .lockstep_timeouts
                .store(lock.timeouts(), Ordering::Relaxed);
            self.counters
                .lockstep_ignored
                .store(lock.ignored(), Ordering::Relaxed);
            if !admitted {
                self.fail_safe();
            }
            self.period()?;
        }
        if !self.stop.load(Ordering::Relaxed) {
            // --duration reached: the final state (t = duration), answered by nobody.
            self.out.joint_state(&self.plant, &self.counters);
        }
        Ok(())
    }

    /// Real time: control periods follow the wall clock; each reads the latest command
    /// (zero-order hold between commands), steps, publishes the state.
    fn run_realtime(&mut self) -> Result<(), SimError> {
        let origin = self.origin;
        let period = 1.0 / self.cfg.rate_hz;
        let mut rt = RealTime::new(period, MAX_CATCH_UP);
        rt.steps_due(Duration::ZERO);
        self.out.joint_state(&self.plant, &self.counters);
        let mut max_late = Duration::ZERO;
        while !self.finished() {
            let next = rt.next_due().unwrap_or_default();
            let now = origin.elapsed();
            if next > now {
                std::thread::sleep(next - now);
            }
            let now = origin.elapsed();
            let due = rt.steps_due(now);
            if due == 0 {
                continue;
            }
            let late = now.saturating_sub(next);
            if late > max_late {
                max_late = late;
                self.counters
                    .max_late_us
                    .store(late.as_micros() as u64, Ordering::Relaxed);
            }
            add(&self.counters.overruns, due - 1);
            self.counters
                .dropped_periods
                .store(rt.dropped(), Ordering::Relaxed);
            for _ in 0..due {
                // A command admitted now drives this period, however late the sim read it.
                // (The teacher's demonstration applies no torque: commands are not read.)
                if self.teacher.is_none() {
                    let (cmd, fresh) = self.inputs.commands.read();
                    if !(fresh && self.admit(&cmd)) {
                        self.fail_safe();
                    }
                }
                self.period()?;
                self.out.joint_state(&self.plant, &self.counters);
                if self.finished() {
                    break;
                }
            }
        }
        Ok(())
    }

    /// Hands a command (from the configured controller source: the subscriber dropped the
    /// others) to the plant's gate, which rejects stale ones (`handsync_sim::CommandOrder`:
    /// a strictly increasing sequence per session, sessions ordered by stamp) and clamps.
    fn admit(&mut self, cmd: &CommandSlot) -> bool {
        let clamped_before = self.plant.command_stats().clamped_commands;
        let order = CommandOrder {
            sequence: cmd.sequence,
            stamp_ns: cmd.stamp_ns,
        };
        let sessions_before = self.plant.command_sessions();
        let result = self.plant.command_ordered(order, &cmd.torque);
        if self.plant.command_sessions() > sessions_before && sessions_before > 0 {
            tracing::info!(
                "torque commands: a new session (sequence {} after a restart of the controller)",
                cmd.sequence
            );
        }
        match result {
            Ok(()) => {
                let arrived = self.arrival(cmd);
                self.watchdog.valid_command(arrived);
                add(&self.counters.commands_accepted, 1);
                if self.plant.command_stats().clamped_commands > clamped_before {
                    add(&self.counters.commands_clamped, 1);
                }
                if !self.commanded && cmd.active {
                    self.commanded = true;
                    let now = self.plant.time();
                    self.hand_over = self
                        .cfg
                        .release_after
                        .map(|s| HandOver::starting(now, s, self.cfg.grip_wait));
                }
                true
            }
            Err(e) => {
                match e {
                    CommandError::Stale { .. } | CommandError::OldSession { .. } => {
                        add(&self.counters.commands_stale, 1)
                    }
                    // The bus subscriber already drops these; counted as stale would mislead.
                    _ => add(&self.counters.commands_invalid, 1),
                }
                self.reject_log.record(&e);
                false
            }
        }
    }

    /// The fail-safe's clock: the wall clock since the schedule's origin in realtime, the
    /// simulated time in lockstep (where the plant itself waits for the controller).
    fn plant_clock(&self) -> Duration {
        match self.cfg.stepping {
            Stepping::Realtime => self.origin.elapsed(),
            Stepping::Lockstep => Duration::from_secs_f64(self.plant.time().max(0.0)),
        }
    }

    /// When `cmd` arrived, on the fail-safe's clock.
    fn arrival(&self, cmd: &CommandSlot) -> Duration {
        match (self.cfg.stepping, cmd.arrived) {
            (Stepping::Realtime, Some(at)) => at.saturating_duration_since(self.origin),
            _ => self.plant_clock(),
        }
    }

    /// Before each period without a newly admitted command: no valid command for
    /// `--command-timeout-ms` → zero torque (held until the next valid command), counted in
    /// health and logged once per burst.
    fn fail_safe(&mut self) {
        let Some(fired) = self.watchdog.check(self.plant_clock()) else {
            return;
        };
        self.plant.zero_torque();
        add(&self.counters.command_timeouts, 1);
        self.counters
            .last_timeout_us
            .store(fired.silence.as_micros() as u64, Ordering::Relaxed);
        self.timeout_log.record(&format_args!(
            "no valid torque command for {:.3} ms (timeout {:.3} ms): zero torque from t = {:.3} s",
            fired.silence.as_secs_f64() * 1e3,
            self.watchdog.timeout().as_secs_f64() * 1e3,
            self.plant.time()
        ));
    }

    /// Disturbances and wrist profiles that arrived since the last period.
    fn apply_requests(&mut self) {
        while let Ok((_, m)) = self.inputs.disturbances.try_recv() {
            let palm = self.plant.palm_pose().rotation;
            let result = disturbance(&m, &palm).and_then(|r| {
                match r {
                    DisturbanceRequest::Apply(d) => self.plant.disturb(d),
                    DisturbanceRequest::Clear => self.plant.clear_disturbances(),
                }
                .map_err(|e| e.to_string())
            });
            match result {
                Ok(()) => add(&self.counters.disturbances_applied, 1),
                Err(e) => {
                    add(&self.counters.disturbances_rejected, 1);
                    self.request_log.record(&format!("disturbance: {e}"));
                }
            }
        }
        while let Ok((_, m)) = self.inputs.wrist.try_recv() {
            match self.plant.set_wrist_profile(m.target_angle, m.duration_s) {
                Ok(()) => add(&self.counters.disturbances_applied, 1),
                Err(e) => {
                    add(&self.counters.disturbances_rejected, 1);
                    self.request_log.record(&format!("wrist profile: {e}"));
                }
            }
        }
    }

    /// One control period: requests, release, physics steps with the sensor outputs due.
    fn period(&mut self) -> Result<(), SimError> {
        self.apply_requests();
        if let Some(h) = self.hand_over {
            let gripped = self.plant.object_contacts().iter().all(Option::is_some);
            if let Some(why) = h.due(self.plant.time(), gripped) {
                self.hand_over = None;
                if self.plant.object_held() {
                    self.plant.release_object()?;
                    let how = match why {
                        Release::Gripped => "every fingertip on it",
                        Release::WaitedOut => "--grip-wait ran out without every fingertip on it",
                    };
                    tracing::info!("object released at t = {:.3} s ({how})", self.plant.time());
                }
            }
        }
        for _ in 0..self.cfg.steps_per_period {
            match self.teacher.as_mut() {
                Some(teacher) => {
                    let frame = teacher.frame(self.plant.time() + self.plant.timestep());
                    self.plant
                        .pose_kinematically(&frame.hand_q, &frame.object_in_palm)?;
                    self.teacher_frame = Some(frame);
                }
                None => {
                    if self.cfg.hold_hand && !self.commanded {
                        self.plant.hold_hand_at_start()?;
                    }
                    self.plant.step()?
                }
            }
            self.publish_sensors();
        }
        add(&self.counters.periods, 1);
        self.counters
            .sim_time_ns
            .store(crate::convert::sim_ns(self.plant.time()), Ordering::Relaxed);
        Ok(())
    }

    /// Object pose, tactile and contact outputs due at the plant's current time.
    fn publish_sensors(&mut self) {
        let t = self.plant.time();
        if self.object_due.due(t) {
            self.out.object(&self.plant, &self.counters);
            if let Some(frame) = &self.teacher_frame {
                self.out.teacher_phase(frame, &self.plant, &self.counters);
            }
        }
        self.out.tactile(&mut self.plant, &self.counters);
        if self.contact_due.due(t) {
            self.out.contacts(&self.plant, &self.counters);
        }
    }
}
