//! Logs a rejected grasp plan or task goal once per burst: the first rejection, then again
//! only when the reason changes or after a quiet gap, with how many identical ones were
//! suppressed in between (the grasp service publishes plans at its own rate, and a plan that
//! is not FORCE_CLOSURE is rejected every time).

use std::sync::Mutex;
use std::time::{Duration, Instant};

/// A burst of identical rejections ends after this long without one.
const QUIET_GAP: Duration = Duration::from_secs(2);

/// Per-source state: the last reason logged, when the last rejection came, how many since.
#[derive(Debug)]
pub struct RepeatLog {
    what: &'static str,
    state: Mutex<Option<(String, Instant, u64)>>,
}

impl RepeatLog {
    pub fn new(what: &'static str) -> RepeatLog {
        RepeatLog {
            what,
            state: Mutex::new(None),
        }
    }

    /// Records one rejection; returns true when it was logged.
    pub fn record(&self, why: &str) -> bool {
        self.record_at(why, Instant::now())
    }

    fn record_at(&self, why: &str, now: Instant) -> bool {
        let Ok(mut state) = self.state.lock() else {
            return false;
        };
        match &mut *state {
            Some((reason, last, suppressed))
                if reason == why && now.duration_since(*last) < QUIET_GAP =>
            {
                *last = now;
                *suppressed += 1;
                false
            }
            previous => {
                match previous.as_ref() {
                    Some((reason, _, n)) if *n > 0 => tracing::warn!(
                        "{} ignored: {why} ({n} more ignored before: {reason})",
                        self.what
                    ),
                    _ => tracing::warn!("{} ignored: {why}", self.what),
                }
                *previous = Some((why.to_owned(), now, 0));
                true
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logs_first_of_a_burst_then_on_change_or_after_a_gap() {
        let log = RepeatLog::new("grasp plan");
        let t0 = Instant::now();
        assert!(log.record_at("status 4", t0));
        for k in 1..100 {
            assert!(!log.record_at("status 4", t0 + Duration::from_millis(10 * k)));
        }
        assert!(log.record_at("status 2", t0 + Duration::from_millis(1000)));
        assert!(!log.record_at("status 2", t0 + Duration::from_millis(1100)));
        assert!(log.record_at("status 2", t0 + Duration::from_millis(1100) + QUIET_GAP));
    }
}
