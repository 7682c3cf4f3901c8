//! The phases of one trial, driven by what the bus shows (pure logic: the runner feeds it
//! events in simulated time, it says when to take the reference and when the trial is over).
//!
//! wait for the controller's first ACTIVE command (t_a) → grasp: the sim lets go of the
//! object at the first moment after t_a + release_after that every fingertip touches it, or
//! at t_a + release_after + grip_wait (the sim's own rule, replicated from its ground-truth
//! contacts) → settle → reference (the experiment's motion command goes out) → motion →
//! done.

use crate::protocol::{Experiment, Protocol};

/// Where a trial is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Phase {
    /// Waiting for the controller's first ACTIVE command.
    WaitActive,
    /// Closing on the object until the sim lets go of it.
    Grasp {
        /// When the first ACTIVE command was seen (simulated s).
        active_t: f64,
    },
    /// From the release to the reference.
    Settle {
        /// When the sim let go of the object (simulated s).
        release_t: f64,
    },
    /// The experiment's motion, from the reference.
    Motion {
        /// When the reference was taken (simulated s).
        reference_t: f64,
    },
    /// The motion is over: judged.
    Done,
}

impl Phase {
    /// For the lab status message.
    pub fn name(&self, experiment: Experiment) -> &'static str {
        match self {
            Phase::WaitActive => "start",
            Phase::Grasp { .. } => "grasp",
            Phase::Settle { .. } => "settle",
            Phase::Motion { .. } => match experiment {
                Experiment::WristRotation => "rotate",
                Experiment::InHand => "manipulate",
            },
            Phase::Done => "judged",
        }
    }
}

/// What the runner does after an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Nothing new.
    Continue,
    /// Take this sample as the reference and send the experiment's command.
    Reference,
    /// The motion is over.
    Finish,
}

/// The phases of one trial, from the events the runner feeds it.
#[derive(Debug, Clone)]
pub struct Schedule {
    protocol: Protocol,
    experiment: Experiment,
    release_after: f64,
    phase: Phase,
}

impl Schedule {
    /// `release_after`: this replicate's hand-over time (the sim's `--release-after`).
    pub fn new(protocol: Protocol, experiment: Experiment, release_after: f64) -> Schedule {
        Schedule {
            protocol,
            experiment,
            release_after,
            phase: Phase::WaitActive,
        }
    }

    /// Where the trial is now.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The controller's first ACTIVE command was seen at simulated time `t`.
    pub fn on_active(&mut self, t: f64) {
        if self.phase == Phase::WaitActive {
            self.phase = Phase::Grasp { active_t: t };
        }
    }

    /// An object sample at simulated time `t`; `gripped`: every fingertip touches it.
    pub fn on_sample(&mut self, t: f64, gripped: bool) -> Step {
        match self.phase {
            Phase::WaitActive | Phase::Done => Step::Continue,
            Phase::Grasp { active_t } => {
                let earliest = active_t + self.release_after;
                if t >= earliest && (gripped || t >= earliest + self.protocol.grip_wait) {
                    self.phase = Phase::Settle { release_t: t };
                }
                Step::Continue
            }
            Phase::Settle { release_t } => {
                if t >= release_t + self.protocol.settle_s {
                    self.phase = Phase::Motion { reference_t: t };
                    Step::Reference
                } else {
                    Step::Continue
                }
            }
            Phase::Motion { reference_t } => {
                if t >= reference_t + self.protocol.motion_s(self.experiment) {
                    self.phase = Phase::Done;
                    Step::Finish
                } else {
                    Step::Continue
                }
            }
        }
    }

    /// Simulated seconds since the reference (None before it).
    pub fn since_reference(&self, t: f64) -> Option<f64> {
        match self.phase {
            Phase::Motion { reference_t } => Some(t - reference_t),
            _ => None,
        }
    }

    /// The latest simulated time at which the trial can end (to bound the sim's run).
    pub fn latest_end(&self) -> f64 {
        self.release_after
            + self.protocol.grip_wait
            + self.protocol.settle_s
            + self.protocol.motion_s(self.experiment)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_through_the_phases_in_simulated_time() {
        let p = Protocol::full();
        let mut s = Schedule::new(p, Experiment::WristRotation, 3.0);
        assert_eq!(s.on_sample(1.0, true), Step::Continue);
        s.on_active(0.5);
        assert_eq!(
            s.on_sample(3.0, true),
            Step::Continue,
            "before release_after"
        );
        assert!(matches!(s.phase(), Phase::Grasp { .. }));
        s.on_sample(3.6, true);
        assert_eq!(s.phase(), Phase::Settle { release_t: 3.6 });
        assert_eq!(s.on_sample(4.5, true), Step::Continue);
        assert_eq!(s.on_sample(4.6, true), Step::Reference);
        assert_eq!(s.since_reference(5.6), Some(1.0));
        assert_eq!(s.on_sample(7.5, true), Step::Continue);
        assert_eq!(s.on_sample(7.6, true), Step::Finish);
        assert_eq!(s.phase(), Phase::Done);
        assert_eq!(s.on_sample(9.0, true), Step::Continue);
    }

    #[test]
    fn without_a_grip_the_release_waits_out_grip_wait() {
        let p = Protocol::full();
        let mut s = Schedule::new(p, Experiment::InHand, 3.0);
        s.on_active(0.0);
        s.on_sample(5.9, false);
        assert!(matches!(s.phase(), Phase::Grasp { .. }));
        s.on_sample(6.0, false);
        assert_eq!(s.phase(), Phase::Settle { release_t: 6.0 });
        assert!(s.latest_end() >= 3.0 + p.grip_wait + p.settle_s + p.manipulate_s);
    }
}
