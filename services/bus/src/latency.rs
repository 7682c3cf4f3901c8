//! Latency summaries: the percentiles every benchmark and `handsync bus ping` report.

use std::time::Duration;

/// Order statistics of a set of durations, in microseconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Percentiles {
    /// Number of samples.
    pub count: usize,
    /// Median.
    pub p50: f64,
    /// 90th percentile.
    pub p90: f64,
    /// 99th percentile.
    pub p99: f64,
    /// 99.9th percentile.
    pub p999: f64,
    /// Largest sample.
    pub max: f64,
    /// Arithmetic mean.
    pub mean: f64,
}

impl Percentiles {
    /// Summarises `samples` (sorted in place). `None` when empty.
    pub fn of(samples: &mut [Duration]) -> Option<Percentiles> {
        if samples.is_empty() {
            return None;
        }
        samples.sort_unstable();
        let us = |d: Duration| d.as_nanos() as f64 / 1e3;
        // Nearest-rank percentile.
        let at = |p: f64| {
            // The epsilon keeps 0.999 × 1000 from rounding up past 999.
            let rank = ((p / 100.0) * samples.len() as f64 - 1e-9).ceil() as usize;
            us(samples[rank.clamp(1, samples.len()) - 1])
        };
        let mean = samples.iter().map(|d| us(*d)).sum::<f64>() / samples.len() as f64;
        Some(Percentiles {
            count: samples.len(),
            p50: at(50.0),
            p90: at(90.0),
            p99: at(99.0),
            p999: at(99.9),
            max: us(samples[samples.len() - 1]),
            mean,
        })
    }

    /// One table row: `name  n  p50  p90  p99  p99.9  max` (µs).
    pub fn row(&self, name: &str) -> String {
        format!(
            "{name:<40} {:>8} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1}",
            self.count, self.p50, self.p90, self.p99, self.p999, self.max
        )
    }

    /// The header matching [`Percentiles::row`].
    pub fn header() -> String {
        format!(
            "{:<40} {:>8} {:>9} {:>9} {:>9} {:>9} {:>9}",
            "(µs)", "n", "p50", "p90", "p99", "p99.9", "max"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let mut v: Vec<Duration> = (1..=1000).rev().map(Duration::from_micros).collect();
        let p = Percentiles::of(&mut v).unwrap();
        assert_eq!(p.count, 1000);
        assert_eq!(p.p50, 500.0);
        assert_eq!(p.p99, 990.0);
        assert_eq!(p.p999, 999.0);
        assert_eq!(p.max, 1000.0);
        assert!((p.mean - 500.5).abs() < 1e-9);
        assert!(Percentiles::of(&mut []).is_none());
    }
}
