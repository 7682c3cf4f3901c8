//! Deadline and period-jitter accounting, and the stale-state watchdog, in integer ns.

/// Buckets of the jitter histogram: 1 µs wide, 0 ..< JITTER_BUCKETS µs, the last one open.
pub const JITTER_BUCKETS: usize = 10_000;

/// A fixed-size histogram of period jitter (1 µs buckets), filled without allocating.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JitterHistogram {
    counts: [u32; JITTER_BUCKETS],
    total: u64,
    max_ns: u64,
}

impl Default for JitterHistogram {
    fn default() -> Self {
        Self {
            counts: [0; JITTER_BUCKETS],
            total: 0,
            max_ns: 0,
        }
    }
}

impl JitterHistogram {
    /// Adds one sample.
    pub fn record(&mut self, jitter_ns: u64) {
        let b = ((jitter_ns / 1000) as usize).min(JITTER_BUCKETS - 1);
        self.counts[b] = self.counts[b].saturating_add(1);
        self.total += 1;
        self.max_ns = self.max_ns.max(jitter_ns);
    }

    /// Samples recorded.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// Largest sample, ns.
    pub fn max_ns(&self) -> u64 {
        self.max_ns
    }

    /// The upper edge (µs) of the bucket holding quantile `p` ∈ [0, 1]; None when empty.
    pub fn quantile_us(&self, p: f64) -> Option<u64> {
        if self.total == 0 {
            return None;
        }
        let rank = ((p.clamp(0.0, 1.0) * self.total as f64).ceil() as u64).max(1);
        let mut seen = 0u64;
        for (b, &c) in self.counts.iter().enumerate() {
            seen += u64::from(c);
            if seen >= rank {
                return Some(b as u64 + 1);
            }
        }
        Some(JITTER_BUCKETS as u64)
    }

    /// Non-empty buckets as (lower edge µs, count).
    pub fn buckets(&self) -> impl Iterator<Item = (u64, u32)> + '_ {
        self.counts
            .iter()
            .enumerate()
            .filter(|(_, c)| **c > 0)
            .map(|(b, c)| (b as u64, *c))
    }
}

/// Per-cycle timing of the loop.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CycleTiming {
    period_ns: u64,
    last_start_ns: Option<u64>,
    deadline_misses: u64,
    last_jitter_ns: u64,
    last_loop_ns: u64,
    jitter: JitterHistogram,
}

impl CycleTiming {
    /// Accounting for a nominal period (ns, ≥ 1).
    pub fn new(period_ns: u64) -> Self {
        Self {
            period_ns: period_ns.max(1),
            last_start_ns: None,
            deadline_misses: 0,
            last_jitter_ns: 0,
            last_loop_ns: 0,
            jitter: JitterHistogram::default(),
        }
    }

    /// The period-jitter histogram so far.
    pub fn jitter_histogram(&self) -> &JitterHistogram {
        &self.jitter
    }

    /// The nominal period, ns.
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }

    /// Records a cycle released at `release_ns` (timer tick or state arrival), started at
    /// `start_ns` and finished at `end_ns`. Its deadline is release + one period; the period
    /// jitter is |start − previous start − period|. Returns whether the deadline was missed.
    pub fn record(&mut self, release_ns: u64, start_ns: u64, end_ns: u64) -> bool {
        if let Some(prev) = self.last_start_ns {
            let actual = start_ns.saturating_sub(prev);
            self.last_jitter_ns = actual.abs_diff(self.period_ns);
            self.jitter.record(self.last_jitter_ns);
        }
        self.last_start_ns = Some(start_ns);
        self.last_loop_ns = end_ns.saturating_sub(start_ns);
        let missed = end_ns > release_ns.saturating_add(self.period_ns);
        if missed {
            self.deadline_misses += 1;
        }
        missed
    }

    /// Deadlines missed so far.
    pub fn deadline_misses(&self) -> u64 {
        self.deadline_misses
    }

    /// Period jitter of the last cycle, ns.
    pub fn last_jitter_ns(&self) -> u64 {
        self.last_jitter_ns
    }

    /// Compute time of the last cycle, ns.
    pub fn last_loop_ns(&self) -> u64 {
        self.last_loop_ns
    }
}

/// Joint state older than `stale_periods` periods counts as stale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Watchdog {
    limit_ns: u64,
}

impl Watchdog {
    /// A watchdog of `stale_periods` (≥ 1) periods of `period_ns`.
    pub fn new(period_ns: u64, stale_periods: u32) -> Self {
        Self {
            limit_ns: period_ns.saturating_mul(u64::from(stale_periods.max(1))),
        }
    }

    /// The age limit, ns.
    pub fn limit_ns(&self) -> u64 {
        self.limit_ns
    }

    /// Whether a state that arrived at `arrival_ns` is stale at `now_ns`.
    pub fn is_stale(&self, arrival_ns: u64, now_ns: u64) -> bool {
        now_ns.saturating_sub(arrival_ns) > self.limit_ns
    }
}
