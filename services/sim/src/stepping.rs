//! Stepping policies as pure logic (no clock, no bus): the caller passes the time. The bus
//! layer drives them; tests drive them with made-up times.
//!
//! * [`Lockstep`]: step k+1 only after the command answering state k arrived, or after a
//!   timeout (then the last command is held). Deterministic, as fast as the loop allows.
//! * [`RealTime`]: physics time follows the wall clock; the last command is held between
//!   commands (zero-order hold, which the plant does by construction: ctrl persists).

use std::time::Duration;

/// What the loop should do now.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepDecision {
    /// Step now: the awaited command arrived (or nothing is awaited).
    Step,
    /// The command did not arrive in time: step anyway, holding the last command.
    StepAfterTimeout,
    /// Keep waiting.
    Wait,
}

/// Lockstep: one physics step (or one control period) per answered state.
#[derive(Debug, Clone)]
pub struct Lockstep {
    timeout: Duration,
    awaiting: Option<(u64, Duration)>,
    answered: bool,
    timeouts: u64,
    ignored: u64,
}

impl Lockstep {
    /// Lockstep that waits at most `timeout` for each answer.
    pub fn new(timeout: Duration) -> Lockstep {
        Lockstep {
            timeout,
            awaiting: None,
            answered: false,
            timeouts: 0,
            ignored: 0,
        }
    }

    /// State `seq` was published at `now`; the next step waits for its answer.
    pub fn state_published(&mut self, seq: u64, now: Duration) {
        self.awaiting = Some((seq, now));
        self.answered = false;
    }

    /// A command answering state `answers` arrived. Returns whether it is the awaited answer;
    /// answers to other states are counted as ignored.
    pub fn command_received(&mut self, answers: u64) -> bool {
        match self.awaiting {
            Some((seq, _)) if seq == answers && !self.answered => {
                self.answered = true;
                true
            }
            _ => {
                self.ignored += 1;
                false
            }
        }
    }

    /// Decide at `now`. A `Step` or `StepAfterTimeout` consumes the awaited state.
    pub fn poll(&mut self, now: Duration) -> StepDecision {
        match self.awaiting {
            None => StepDecision::Step,
            Some(_) if self.answered => {
                self.awaiting = None;
                StepDecision::Step
            }
            Some((_, published)) if now.saturating_sub(published) >= self.timeout => {
                self.awaiting = None;
                self.timeouts += 1;
                StepDecision::StepAfterTimeout
            }
            Some(_) => StepDecision::Wait,
        }
    }

    /// The state whose answer is awaited, if any (so a caller can check a command before
    /// accepting it as the answer).
    pub fn awaiting(&self) -> Option<u64> {
        self.awaiting.filter(|_| !self.answered).map(|(seq, _)| seq)
    }

    /// Latest time to poll again while waiting.
    pub fn deadline(&self) -> Option<Duration> {
        self.awaiting.map(|(_, t)| t + self.timeout)
    }

    /// Steps taken without the answer (the last command held).
    pub fn timeouts(&self) -> u64 {
        self.timeouts
    }

    /// Commands that answered no awaited state (late, duplicate or foreign).
    pub fn ignored(&self) -> u64 {
        self.ignored
    }
}

/// Real time: how many physics steps are due so that simulated time tracks wall time.
#[derive(Debug, Clone)]
pub struct RealTime {
    dt: f64,
    max_catch_up: u64,
    origin: Option<Duration>,
    steps_done: u64,
    dropped: u64,
}

impl RealTime {
    /// `dt`: physics timestep (s); `max_catch_up`: most steps run in one call when behind (the
    /// rest are dropped: the sim slips behind the wall clock rather than bursting).
    pub fn new(dt: f64, max_catch_up: u64) -> RealTime {
        RealTime {
            dt,
            max_catch_up: max_catch_up.max(1),
            origin: None,
            steps_done: 0,
            dropped: 0,
        }
    }

    /// Steps to run now (wall time `now`); the first call anchors the clock and returns 0.
    pub fn steps_due(&mut self, now: Duration) -> u64 {
        let Some(origin) = self.origin else {
            self.origin = Some(now);
            return 0;
        };
        let target = (now.saturating_sub(origin).as_secs_f64() / self.dt).floor() as u64;
        let due = target.saturating_sub(self.steps_done);
        if due > self.max_catch_up {
            self.dropped += due - self.max_catch_up;
            self.steps_done = target;
            self.max_catch_up
        } else {
            self.steps_done += due;
            due
        }
    }

    /// Wall time at which the next step is due.
    pub fn next_due(&self) -> Option<Duration> {
        self.origin
            .map(|o| o + Duration::from_secs_f64((self.steps_done + 1) as f64 * self.dt))
    }

    /// Steps skipped because the loop fell behind by more than `max_catch_up`.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

/// A fixed-rate schedule in simulated time (object pose at 250 Hz, contacts at 60 Hz): due
/// at `period`, `2·period`, ... and at `0` when `from_start`. When a call comes late it is due
/// once and the schedule skips to the next multiple (no bursts).
#[derive(Debug, Clone)]
pub struct SimSchedule {
    period: f64,
    next: f64,
}

impl SimSchedule {
    /// Tolerance on simulated time comparisons (timesteps accumulate rounding).
    const EPS: f64 = 1e-9;

    /// `rate_hz` must be finite and positive (`None` otherwise).
    pub fn new(rate_hz: f64, from_start: bool) -> Option<SimSchedule> {
        (rate_hz.is_finite() && rate_hz > 0.0).then(|| SimSchedule {
            period: 1.0 / rate_hz,
            next: if from_start { 0.0 } else { 1.0 / rate_hz },
        })
    }

    /// Whether an output is due at simulated time `t` (s); consumes it.
    pub fn due(&mut self, t: f64) -> bool {
        if t + Self::EPS < self.next {
            return false;
        }
        while self.next <= t + Self::EPS {
            self.next += self.period;
        }
        true
    }

    /// The output period (s).
    pub fn period(&self) -> f64 {
        self.period
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: fn(u64) -> Duration = Duration::from_millis;

    #[test]
    fn lockstep_waits_for_the_answer_to_the_published_state() {
        let mut l = Lockstep::new(MS(50));
        assert_eq!(l.poll(MS(0)), StepDecision::Step);
        l.state_published(1, MS(0));
        assert_eq!(l.poll(MS(10)), StepDecision::Wait);
        assert!(!l.command_received(0), "answer to an older state");
        assert_eq!(l.poll(MS(20)), StepDecision::Wait);
        assert!(l.command_received(1));
        assert!(!l.command_received(1), "duplicate answer");
        assert_eq!(l.poll(MS(21)), StepDecision::Step);
        assert_eq!(l.ignored(), 2);
        l.state_published(2, MS(30));
        assert_eq!(l.deadline(), Some(MS(80)));
        assert_eq!(l.poll(MS(79)), StepDecision::Wait);
        assert_eq!(l.poll(MS(80)), StepDecision::StepAfterTimeout);
        assert_eq!(l.timeouts(), 1);
        assert_eq!(l.poll(MS(81)), StepDecision::Step);
    }

    #[test]
    fn awaiting_names_the_unanswered_state() {
        let mut l = Lockstep::new(MS(5));
        assert_eq!(l.awaiting(), None);
        l.state_published(7, MS(0));
        assert_eq!(l.awaiting(), Some(7));
        assert!(l.command_received(7));
        assert_eq!(l.awaiting(), None, "answered");
    }

    #[test]
    fn sim_schedule_counts_outputs_per_simulated_second() {
        let mut s = SimSchedule::new(250.0, true).expect("rate");
        let dt = 0.001;
        let n = (0..=1000).filter(|k| s.due(*k as f64 * dt)).count();
        assert_eq!(n, 251, "t = 0, 4 ms, ..., 1000 ms");
        let mut s = SimSchedule::new(60.0, false).expect("rate");
        let n = (0..1000).filter(|k| s.due(*k as f64 * dt)).count();
        assert_eq!(n, 59, "1/60 s ... 59/60 s within [0, 1) s");
        let mut s = SimSchedule::new(100.0, false).expect("rate");
        assert!(s.due(0.05), "late: due once");
        assert!(!s.due(0.0505));
        assert!(s.due(0.06));
        assert!(SimSchedule::new(0.0, true).is_none());
        assert!(SimSchedule::new(f64::NAN, true).is_none());
    }

    #[test]
    fn real_time_tracks_the_wall_clock_and_caps_catch_up() {
        let mut r = RealTime::new(0.001, 20);
        assert_eq!(r.steps_due(MS(100)), 0);
        assert_eq!(r.steps_due(MS(105)), 5);
        assert_eq!(r.steps_due(MS(105)), 0);
        assert_eq!(r.next_due(), Some(MS(106)));
        assert_eq!(r.steps_due(MS(115)), 10);
        assert_eq!(r.steps_due(MS(215)), 20);
        assert_eq!(r.dropped(), 80);
        assert_eq!(r.steps_due(MS(216)), 1);
    }
}
