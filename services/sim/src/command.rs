//! Torque commands at the boundary: reject wrong length, NaN/inf and stale commands (each
//! counted; freshness: [`CommandOrder`]), clamp everything else to the motors' limits (counted
//! too); and the plant's fail-safe, [`CommandWatchdog`]: no valid command for a while → zero
//! torque.

use crate::error::{CommandError, SimError};
use std::time::Duration;

/// Counters of what arrived.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CommandStats {
    /// Commands applied.
    pub accepted: u64,
    /// Rejected: not 16 values.
    pub rejected_wrong_length: u64,
    /// Rejected: a NaN or infinite value.
    pub rejected_non_finite: u64,
    /// Rejected: not fresh (see [`CommandOrder`]).
    pub rejected_stale: u64,
    /// Accepted commands with at least one value outside the limits.
    pub clamped_commands: u64,
    /// Individual values clamped.
    pub clamped_values: u64,
}

impl CommandStats {
    /// Commands rejected, for any reason.
    pub fn rejected(&self) -> u64 {
        self.rejected_wrong_length + self.rejected_non_finite + self.rejected_stale
    }
}

/// Where a command stands in its (one, configured) publisher's stream: its header's sequence
/// number and stamp (ns; 0 = unstamped).
///
/// Freshness: a session is a run of commands with strictly increasing sequence numbers; it
/// starts with the first command the gate accepts and its stamp. A command is fresh when its
/// sequence is greater than the last accepted one and it is not stamped before the session
/// started, or — a restarted publisher numbering from 1 again — when its stamp is later than
/// the last accepted command's (a new session starts). Everything else is stale: a duplicate,
/// a command overtaken by a later one, a replay of this session (stamped earlier) or of an
/// older session (stamped before this one started, whatever its sequence). The stamp orders
/// sessions only; inside one the sequence alone counts (a wall clock stepped back mid-session
/// rejects commands only if it goes back past the session's start).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CommandOrder {
    /// The header's sequence number.
    pub sequence: u64,
    /// The header's stamp (ns; 0 = unstamped).
    pub stamp_ns: u64,
}

/// Validates and clamps 16-joint torque commands against per-joint ranges.
#[derive(Debug, Clone)]
pub struct TorqueGate {
    ranges: [(f64, f64); 16],
    last: Option<CommandOrder>,
    session_start_ns: u64,
    sessions: u64,
    stats: CommandStats,
}

impl TorqueGate {
    /// A gate clamping joint `j` to `ranges[j]` (N·m), with no command seen yet.
    pub fn new(ranges: [(f64, f64); 16]) -> TorqueGate {
        TorqueGate {
            ranges,
            last: None,
            session_start_ns: 0,
            sessions: 0,
            stats: CommandStats::default(),
        }
    }

    /// What arrived so far.
    pub fn stats(&self) -> CommandStats {
        self.stats
    }

    /// The per-joint torque ranges (N·m).
    pub fn ranges(&self) -> &[(f64, f64); 16] {
        &self.ranges
    }

    /// Forget the last accepted command (the plant restarted: anything fresh may start a
    /// session).
    pub fn reset_sequence(&mut self) {
        self.last = None;
        self.session_start_ns = 0;
    }

    /// Sessions started so far ([`CommandOrder`]): 1 for one publisher that never restarted.
    pub fn sessions(&self) -> u64 {
        self.sessions
    }

    /// Check `tau`, clamp it into `out`. With `seq`, also reject a sequence number not newer
    /// than the last accepted one (unstamped: [`Self::admit_ordered`] with stamp 0). On error
    /// `out` is untouched.
    pub fn admit(
        &mut self,
        seq: Option<u64>,
        tau: &[f64],
        out: &mut [f64; 16],
    ) -> Result<(), CommandError> {
        let order = seq.map(|sequence| CommandOrder {
            sequence,
            stamp_ns: 0,
        });
        self.admit_ordered(order, tau, out)
    }

    /// Whether `o` may follow the last accepted command, and if so whether it starts a new
    /// session (the rule: [`CommandOrder`]).
    fn freshness(&self, o: CommandOrder) -> Result<bool, CommandError> {
        let Some(last) = self.last else {
            return Ok(true);
        };
        if o.stamp_ns < self.session_start_ns {
            return Err(CommandError::OldSession {
                stamp_ns: o.stamp_ns,
                session_start_ns: self.session_start_ns,
            });
        }
        if o.sequence > last.sequence {
            Ok(false)
        } else if o.stamp_ns > last.stamp_ns {
            Ok(true)
        } else {
            Err(CommandError::Stale {
                seq: o.sequence,
                last: last.sequence,
            })
        }
    }

    /// Check `tau`, clamp it into `out`. With `order`, also reject a stale command (the rule:
    /// [`CommandOrder`]). On error `out` is untouched.
    pub fn admit_ordered(
        &mut self,
        order: Option<CommandOrder>,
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
        let new_session = match order.map(|o| self.freshness(o)).transpose() {
            Ok(n) => n.unwrap_or(false),
            Err(e) => {
                self.stats.rejected_stale += 1;
                return Err(e);
            }
        };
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
        if let Some(o) = order {
            if new_session {
                self.session_start_ns = o.stamp_ns;
                self.sessions += 1;
            }
            self.last = Some(o);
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

    /// How long after the last valid command the torque goes to zero.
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

    #[test]
    fn freshness_per_session_and_sessions_ordered_by_stamp() {
        let mut g = gate();
        let mut out = [0.0; 16];
        let at = |sequence, stamp_ns| Some(CommandOrder { sequence, stamp_ns });
        let mut admit = |g: &mut TorqueGate, o| g.admit_ordered(o, &[0.1; 16], &mut out);
        // A session: sequence strictly increasing.
        assert!(admit(&mut g, at(100, 1_000)).is_ok());
        assert!(admit(&mut g, at(101, 1_001)).is_ok());
        assert!(matches!(
            admit(&mut g, at(101, 1_001)),
            Err(CommandError::Stale { .. })
        ));
        // A replay of this session: earlier sequence, earlier stamp.
        assert!(matches!(
            admit(&mut g, at(100, 1_000)),
            Err(CommandError::Stale { .. })
        ));
        // Inside a session the stamp may go back (a stepped clock), not before its start.
        assert!(admit(&mut g, at(102, 1_000)).is_ok());
        assert!(matches!(
            admit(&mut g, at(103, 999)),
            Err(CommandError::OldSession { .. })
        ));
        // A restarted publisher: sequence from 1, stamped later than anything accepted.
        assert!(admit(&mut g, at(1, 2_000)).is_ok());
        assert!(admit(&mut g, at(2, 2_001)).is_ok());
        // The old session replayed, even with sequence numbers above the new session's: stale.
        assert!(matches!(
            admit(&mut g, at(500, 1_500)),
            Err(CommandError::OldSession { .. })
        ));
        assert_eq!(g.sessions(), 2);
        assert_eq!(g.stats().rejected_stale, 4);
        assert_eq!(g.stats().accepted, 5);
        // Unstamped (stamp 0): the sequence alone counts, and a reset can never be told apart
        // from a replay.
        let mut u = gate();
        assert!(admit(&mut u, at(5, 0)).is_ok());
        assert!(admit(&mut u, at(1, 0)).is_err());
        assert!(admit(&mut u, at(6, 0)).is_ok());
    }
}
