//! Inputs the service refuses (beyond what the typed subscriber already drops): counted by
//! reason, the first of each burst logged, the counts reported in the health detail.

use std::collections::BTreeMap;
use std::fmt::Display;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// A burst ends after this long without a rejection (as the bus's own counters do).
const BURST_GAP: Duration = Duration::from_secs(1);

#[derive(Debug, Default)]
struct State {
    counts: BTreeMap<&'static str, u64>,
    last: Option<Instant>,
    suppressed: u64,
}

/// Rejection counters of the service.
#[derive(Debug, Default)]
pub struct Rejects {
    state: Mutex<State>,
}

impl Rejects {
    /// Count one rejection of `what` (e.g. "contact frame"); log it if it opens a burst.
    pub fn reject(&self, what: &'static str, why: &dyn Display) {
        let now = Instant::now();
        let Ok(mut s) = self.state.lock() else {
            return;
        };
        *s.counts.entry(what).or_insert(0) += 1;
        match s.last {
            Some(last) if now.duration_since(last) < BURST_GAP => {
                s.suppressed += 1;
            }
            _ => {
                let before = std::mem::take(&mut s.suppressed);
                if before > 0 {
                    tracing::warn!(
                        "{what} rejected: {why} ({before} more rejected in the previous burst)"
                    );
                } else {
                    tracing::warn!("{what} rejected: {why}");
                }
            }
        }
        s.last = Some(now);
    }

    /// "rejected: contact frame 3, object state 1", or empty when nothing was rejected.
    pub fn summary(&self) -> String {
        let Ok(s) = self.state.lock() else {
            return String::new();
        };
        if s.counts.is_empty() {
            return String::new();
        }
        let parts: Vec<String> = s.counts.iter().map(|(k, v)| format!("{k} {v}")).collect();
        format!("rejected: {}", parts.join(", "))
    }

    /// Total rejections of `what`.
    #[cfg(test)]
    pub fn count(&self, what: &str) -> u64 {
        self.state
            .lock()
            .map(|s| s.counts.get(what).copied().unwrap_or(0))
            .unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_by_reason() {
        let r = Rejects::default();
        assert_eq!(r.summary(), "");
        r.reject("contact frame", &"bad");
        r.reject("contact frame", &"bad");
        r.reject("object state", &"world frame");
        assert_eq!(r.count("contact frame"), 2);
        assert_eq!(r.summary(), "rejected: contact frame 2, object state 1");
    }
}
