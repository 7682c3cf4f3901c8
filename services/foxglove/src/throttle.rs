//! A per-stream rate limit for the derived channels (the bus may carry telemetry at 1 kHz; a
//! 3-D panel needs tens of updates a second).

use std::time::{Duration, Instant};

/// Lets one event through per `period`: the first always, then the first at least `period`
/// after the last one let through.
#[derive(Debug, Clone)]
pub struct Throttle {
    period: Duration,
    last: Option<Instant>,
    state: Option<i32>,
}

impl Throttle {
    /// At most one event per `period` (zero: every event).
    pub fn new(period: Duration) -> Self {
        Self {
            period,
            last: None,
            state: None,
        }
    }

    /// At most `hz` events a second; `hz` not positive or not finite lets every event through.
    pub fn per_second(hz: f64) -> Self {
        let period = if hz.is_finite() && hz > 0.0 {
            Duration::from_secs_f64(1.0 / hz)
        } else {
            Duration::ZERO
        };
        Self::new(period)
    }

    /// Whether the event at `now` goes through (and, if so, it becomes the last one).
    pub fn allow(&mut self, now: Instant) -> bool {
        let pass = self
            .last
            .is_none_or(|last| now.saturating_duration_since(last) >= self.period);
        if pass {
            self.last = Some(now);
        }
        pass
    }

    /// Like [`Throttle::allow`], but an event whose `state` differs from the last one let
    /// through always goes (a contact that ends must delete its arrow even within the period).
    pub fn allow_or_changed(&mut self, now: Instant, state: i32) -> bool {
        if self.state != Some(state) {
            self.last = Some(now);
            self.state = Some(state);
            return true;
        }
        self.allow(now)
    }
}
