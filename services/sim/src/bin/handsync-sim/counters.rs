//! Counters the simulation thread updates and the health reporter reads (relaxed atomics:
//! each is an independent tally, read for display only).

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

#[derive(Debug, Default)]
pub struct Counters {
    /// Simulated time, ns.
    pub sim_time_ns: AtomicU64,
    pub periods: AtomicU64,
    pub commands_accepted: AtomicU64,
    /// Rejected by the plant's gate (stale sequence; wrong length / NaN never get this far,
    /// the bus subscriber drops those and counts them as invalid).
    pub commands_stale: AtomicU64,
    /// Dropped by the command subscriber: not from the configured controller source.
    pub commands_foreign: AtomicU64,
    /// Rejected by the plant's gate for length / NaN (a second line of defence).
    pub commands_invalid: AtomicU64,
    pub commands_clamped: AtomicU64,
    /// The fail-safe fired: no valid command for `--command-timeout-ms`, torque zeroed.
    pub command_timeouts: AtomicU64,
    /// At the last firing: µs from the last valid command's arrival to the zeroed torque
    /// (the period that first applied zero).
    pub last_timeout_us: AtomicU64,
    /// Commands answering another state than the awaited one (lockstep).
    pub lockstep_ignored: AtomicU64,
    pub lockstep_timeouts: AtomicU64,
    /// Real time: periods that started more than one period late.
    pub overruns: AtomicU64,
    /// Real time: periods skipped because the loop fell too far behind.
    pub dropped_periods: AtomicU64,
    /// Real time: worst lateness of a period start, µs.
    pub max_late_us: AtomicU64,
    pub disturbances_applied: AtomicU64,
    pub disturbances_rejected: AtomicU64,
    pub publish_errors: AtomicU64,
}

pub fn add(c: &AtomicU64, n: u64) {
    c.fetch_add(n, Ordering::Relaxed);
}

pub fn get(c: &AtomicU64) -> u64 {
    c.load(Ordering::Relaxed)
}

/// What the bus subscriber of the command key dropped before the plant saw it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CommandDrops {
    pub invalid: u64,
    pub undecodable: u64,
}

impl Counters {
    /// Every rejected command: dropped by the bus subscriber (wrong length, NaN/inf,
    /// undecodable, another source) or by the plant (stale).
    pub fn rejected_commands(&self, drops: CommandDrops) -> u64 {
        drops.invalid
            + drops.undecodable
            + get(&self.commands_stale)
            + get(&self.commands_invalid)
            + get(&self.commands_foreign)
    }

    /// The health detail line. `rejected commands: N` leads so tools can find it.
    pub fn detail(&self, drops: CommandDrops) -> String {
        format!(
            "rejected commands: {} (invalid {}, undecodable {}, stale {}, foreign {}); sim time {:.3} s, periods {}, \
             commands accepted {}, clamped {}; command timeouts {} (zero torque {:.3} ms after the last valid command); \
             lockstep timeouts {}, ignored answers {}; \
             overruns {}, dropped periods {}, max late {} us; disturbances applied {}, rejected {}; \
             publish errors {}",
            self.rejected_commands(drops),
            drops.invalid + get(&self.commands_invalid),
            drops.undecodable,
            get(&self.commands_stale),
            get(&self.commands_foreign),
            get(&self.sim_time_ns) as f64 * 1e-9,
            get(&self.periods),
            get(&self.commands_accepted),
            get(&self.commands_clamped),
            get(&self.command_timeouts),
            get(&self.last_timeout_us) as f64 * 1e-3,
            get(&self.lockstep_timeouts),
            get(&self.lockstep_ignored),
            get(&self.overruns),
            get(&self.dropped_periods),
            get(&self.max_late_us),
            get(&self.disturbances_applied),
            get(&self.disturbances_rejected),
            get(&self.publish_errors),
        )
    }
}

/// Logs the first event of a burst and how many followed it (once per `gap`).
#[derive(Debug)]
pub struct BurstLog {
    what: &'static str,
    gap: Duration,
    last: Option<Instant>,
    suppressed: u64,
}

impl BurstLog {
    pub fn new(what: &'static str) -> BurstLog {
        BurstLog {
            what,
            gap: Duration::from_secs(1),
            last: None,
            suppressed: 0,
        }
    }

    pub fn record(&mut self, why: &dyn std::fmt::Display) {
        let now = Instant::now();
        match self.last {
            Some(t) if now.duration_since(t) < self.gap => self.suppressed += 1,
            _ => {
                if self.suppressed > 0 {
                    tracing::warn!(
                        "{}: {why} ({} more in the previous burst)",
                        self.what,
                        self.suppressed
                    );
                } else {
                    tracing::warn!("{}: {why}", self.what);
                }
                self.suppressed = 0;
            }
        }
        self.last = Some(now);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detail_leads_with_the_rejected_total() {
        let c = Counters::default();
        add(&c.commands_stale, 2);
        add(&c.commands_foreign, 4);
        let d = c.detail(CommandDrops {
            invalid: 3,
            undecodable: 1,
        });
        assert!(
            d.starts_with("rejected commands: 10 (invalid 3, undecodable 1, stale 2, foreign 4)"),
            "{d}"
        );
    }
}
