//! Per-key counters and the once-per-burst logger for bad payloads.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// A burst of errors ends after this long without one.
pub const BURST_GAP: Duration = Duration::from_secs(1);

/// Counters of one subscribed or published key. `received` counts every sample that arrived;
/// `decode_errors` and `invalid` count those dropped, so `accepted = received − both`.
#[derive(Debug)]
pub struct KeyStats {
    key: String,
    received: AtomicU64,
    decode_errors: AtomicU64,
    invalid: AtomicU64,
    published: AtomicU64,
    burst: BurstLog,
}

impl KeyStats {
    /// Fresh counters for `key`.
    pub fn new(key: &str) -> Self {
        Self {
            key: key.to_string(),
            received: AtomicU64::new(0),
            decode_errors: AtomicU64::new(0),
            invalid: AtomicU64::new(0),
            published: AtomicU64::new(0),
            burst: BurstLog::default(),
        }
    }
    /// The key these counters belong to.
    pub fn key(&self) -> &str {
        &self.key
    }
    /// Samples that arrived.
    pub fn received(&self) -> u64 {
        self.received.load(Ordering::Relaxed)
    }
    /// Samples dropped because they did not decode.
    pub fn decode_errors(&self) -> u64 {
        self.decode_errors.load(Ordering::Relaxed)
    }
    /// Samples dropped because their content was invalid.
    pub fn invalid(&self) -> u64 {
        self.invalid.load(Ordering::Relaxed)
    }
    /// Samples published.
    pub fn published(&self) -> u64 {
        self.published.load(Ordering::Relaxed)
    }
    pub(crate) fn on_received(&self) {
        self.received.fetch_add(1, Ordering::Relaxed);
    }
    pub(crate) fn on_published(&self) {
        self.published.fetch_add(1, Ordering::Relaxed);
    }
    pub(crate) fn on_decode_error(&self, why: &dyn std::fmt::Display) {
        self.decode_errors.fetch_add(1, Ordering::Relaxed);
        self.burst.record(&self.key, "undecodable payload", why);
    }
    pub(crate) fn on_invalid(&self, why: &dyn std::fmt::Display) {
        self.invalid.fetch_add(1, Ordering::Relaxed);
        self.burst.record(&self.key, "invalid message", why);
    }
    /// As the protobuf counters block of a `Health` message.
    pub fn to_proto(&self) -> handsync_proto::v1::KeyCounters {
        handsync_proto::v1::KeyCounters {
            key: self.key.clone(),
            received: self.received(),
            decode_errors: self.decode_errors(),
            invalid: self.invalid(),
            published: self.published(),
        }
    }
}

/// Logs the first error of a burst, counts the rest silently, and reports how many were
/// suppressed when the next burst starts.
#[derive(Debug, Default)]
struct BurstLog {
    state: Mutex<Option<(Instant, u64)>>,
}

impl BurstLog {
    fn record(&self, key: &str, what: &str, why: &dyn std::fmt::Display) {
        let now = Instant::now();
        let Ok(mut state) = self.state.lock() else {
            return;
        };
        match &mut *state {
            Some((last, suppressed)) if now.duration_since(*last) < BURST_GAP => {
                *last = now;
                *suppressed += 1;
            }
            previous => {
                let before = previous.map(|(_, s)| s).unwrap_or(0);
                if before > 0 {
                    tracing::warn!(%key, "{what}, dropped: {why} ({before} more were dropped in the previous burst)");
                } else {
                    tracing::warn!(%key, "{what}, dropped: {why}");
                }
                *previous = Some((now, 0));
            }
        }
    }
}

/// Every key a node counts, for its health message.
#[derive(Debug, Default, Clone)]
pub struct StatsRegistry {
    all: Arc<Mutex<Vec<Arc<KeyStats>>>>,
}

impl StatsRegistry {
    /// Registers new counters for `key`.
    pub fn register(&self, key: &str) -> Arc<KeyStats> {
        let s = Arc::new(KeyStats::new(key));
        if let Ok(mut all) = self.all.lock() {
            all.push(s.clone());
        }
        s
    }
    /// A snapshot of every counter.
    pub fn snapshot(&self) -> Vec<handsync_proto::v1::KeyCounters> {
        self.all
            .lock()
            .map(|a| a.iter().map(|s| s.to_proto()).collect())
            .unwrap_or_default()
    }
    /// Sum of decode errors and invalid messages over every key.
    pub fn total_dropped(&self) -> u64 {
        self.all
            .lock()
            .map(|a| a.iter().map(|s| s.decode_errors() + s.invalid()).sum())
            .unwrap_or(0)
    }
}
