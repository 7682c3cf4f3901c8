//! Torque commands at the boundary: reject wrong length, NaN/inf and stale sequence numbers
//! (each counted), clamp everything else to the motors' limits (counted too); and the plant's
//! fail-safe, [`CommandWatchdog`]: no valid command for a while → zero torque.

use crate::error::{CommandError, SimError};
use std::time::Duration;

/// Counters of what arrived.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CommandStats {
    pub accepted: u64,
    pub rejected_wrong_length: u64,
    pub rejected_non_finite: u64,
    pub rejected_stale: u64,
    /// Accepted commands with at least one value outside the limits.
    pub clamped_commands: u64,
    /// Individual values clamped.
    pub clamped_values: u64,
}

impl CommandStats {
    pub fn rejected(&self) -> u64 {
        self.rejected_wrong_length + self.rejected_non_finite + self.rejected_stale
    }
}

/// Validates and clamps 16-joint torque commands against per-joint ranges.
#[derive(Debug, Clone)]
pub struct TorqueGate {
    ranges: [(f64, f64); 16],
    last_seq: Option<u64>,
    stats: CommandStats,
}

impl TorqueGate {
    pub fn new(ranges: [(f64, f64); 16]) -> TorqueGate {
        TorqueGate {
            ranges,
            last_seq: None,
            stats: CommandStats::default(),
        }
    }

    pub fn stats(&self) -> CommandStats {
        self.stats
    }

    pub fn ranges(&self) -> &[(f64, f64); 16] {
        &self.ranges
    }

    /// Forget the last sequence number (a new session of commands).
    pub fn reset_sequence(&mut self) {
        self.last_seq = None;
    }

    /// Check `tau`, clamp it into `out`. With `seq`, also reject a sequence number not newer
    /// than the last accepted one. On error `out` is untouched.
    pub fn admit(
        &mut self,
        seq: Option<u64>,
        tau: &[f64],
        out: &mut [f64; 16],
    ) -> Result<(), CommandError> {
        if tau.len() != 16 {
            self.stats.rejected_wrong_length += 1;
            return Err(CommandError::WrongLength(tau.len()));
        }
        if let Some((index, &value)) = tau.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            self.stats.rejected_non_finite += 1;
            return Err(CommandError::NonFinite { index, value });
        }
        if let (Some(seq), Some(last)) = (seq, self.last_seq)
            && seq <= last
        {
            self.stats.rejected_stale += 1;
            return Err(CommandError::Stale { seq, last });
        }
        let mut clamped = 0;
        for (i, (&t, &(lo, hi))) in tau.iter().zip(&self.ranges).enumerate() {
            let c = t.clamp(lo, hi);
            if c != t {
                clamped += 1;
            }
            out[i] = c;
        }
        if clamped > 0 {
            self.stats.clamped_commands += 1;
            self.stats.clamped_values += clamped;
        }
        if seq.is_some() {
            self.last_seq = seq;
        }
        self.stats.accepted += 1;
        Ok(())
    }
}

/// The plant's fail-safe, the contract for a real hand driver too: when no valid command
/// arrived for `timeout` on the plant's clock, the plant drops the held command and applies
/// ZERO torque on every joint until the next valid command (no damping: a plant-side q̇ loop
/// would be a controller of its own, and zero is what a driver can always apply). Before the
/// first valid command there is nothing to drop (the torque is zero already).
#[derive(Debug, Clone)]
pub struct CommandWatchdog {
    timeout: Duration,
    last_valid: Option<Duration>,
    tripped: bool,
    trips: u64,
}

/// One firing of the [`CommandWatchdog`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CommandTimeout {
    /// Plant clock of the last valid command's arrival.
    pub last_valid: Duration,
    /// How long after it the watchdog fired (≥ the timeout).
    pub silence: Duration,
}

impl CommandWatchdog {
    /// A watchdog firing after `timeout` (> 0) without a valid command.
    pub fn new(timeout: Duration) -> Result<CommandWatchdog, SimError> {
        if timeout.is_zero() {
            return Err(SimError::Config("the command timeout must be > 0".into()));
        }
        Ok(CommandWatchdog {
            timeout,
            last_valid: None,
            tripped: false,
            trips: 0,
        })
    }

    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// A valid command arrived at `at` (plant clock): the plant applies it, the watchdog rearms.
    pub fn valid_command(&mut self, at: Duration) {
        if self.last_valid.is_none_or(|t| at > t) {
            self.last_valid = Some(at);
        }
        self.tripped = false;
    }

    /// Checks at `now` (plant clock, before a control period). Returns the firing once per
    /// silence: the caller zeroes the torque then; `None` while commands are fresh, before the
    /// first one, and while already tripped.
    pub fn check(&mut self, now: Duration) -> Option<CommandTimeout> {
        let last = self.last_valid?;
        let silence = now.saturating_sub(last);
        if self.tripped || silence < self.timeout {
            return None;
        }
        self.tripped = true;
        self.trips += 1;
        Some(CommandTimeout {
            last_valid: last,
            silence,
        })
    }

    /// Whether the torque is zeroed now (fired, no valid command since).
    pub fn tripped(&self) -> bool {
        self.tripped
    }

    /// How many times it fired.
    pub fn trips(&self) -> u64 {
        self.trips
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gate() -> TorqueGate {
        TorqueGate::new([(-0.7, 0.7); 16])
    }

    #[test]
    fn rejects_and_counts_bad_commands() {
        let mut g = gate();
        let mut out = [0.5; 16];
        assert_eq!(
            g.admit(None, &[0.0; 15], &mut out),
            Err(CommandError::WrongLength(15))
        );
        let mut bad = [0.0; 16];
        bad[3] = f64::NAN;
        assert!(matches!(
            g.admit(None, &bad, &mut out),
            Err(CommandError::NonFinite { index: 3, .. })
        ));
        bad[3] = f64::NEG_INFINITY;
        assert!(g.admit(None, &bad, &mut out).is_err());
        assert_eq!(
            out, [0.5; 16],
            "a rejected command must not change the output"
        );
        assert!(g.admit(Some(5), &[0.0; 16], &mut out).is_ok());
        assert_eq!(
            g.admit(Some(5), &[0.0; 16], &mut out),
            Err(CommandError::Stale { seq: 5, last: 5 })
        );
        assert!(g.admit(Some(4), &[0.0; 16], &mut out).is_err());
        let s = g.stats();
        assert_eq!(
            (
                s.rejected_wrong_length,
                s.rejected_non_finite,
                s.rejected_stale,
                s.accepted
            ),
            (1, 2, 2, 1)
        );
        assert_eq!(s.rejected(), 5);
    }

    #[test]
    fn clamps_to_the_limits() {
        let mut g = gate();
        let mut out = [0.0; 16];
        let mut tau = [0.1; 16];
        tau[0] = 5.0;
        tau[15] = -1e9;
        g.admit(None, &tau, &mut out).expect("finite");
        assert_eq!(out[0], 0.7);
        assert_eq!(out[15], -0.7);
        assert_eq!(out[7], 0.1);
        assert_eq!(
            (g.stats().clamped_commands, g.stats().clamped_values),
            (1, 2)
        );
    }

    #[test]
    fn the_watchdog_fires_once_per_silence_and_rearms_on_a_valid_command() {
        let ms = Duration::from_millis;
        assert!(CommandWatchdog::new(Duration::ZERO).is_err());
        let mut w = CommandWatchdog::new(ms(5)).expect("5 ms");
        assert_eq!(w.check(ms(100)), None, "no command yet: nothing to drop");
        w.valid_command(ms(100));
        assert_eq!(w.check(ms(104)), None);
        let fired = w.check(ms(105)).expect("5 ms of silence");
        assert_eq!((fired.last_valid, fired.silence), (ms(100), ms(5)));
        assert!(w.tripped());
        assert_eq!(w.check(ms(200)), None, "once per silence");
        w.valid_command(ms(201));
        assert!(!w.tripped());
        assert_eq!(w.check(ms(203)), None);
        // A command that arrived before the last one (read late) does not move the deadline back.
        w.valid_command(ms(150));
        assert_eq!(w.check(ms(206)).map(|t| t.silence), Some(ms(5)));
        assert_eq!(w.trips(), 2);
    }
}
