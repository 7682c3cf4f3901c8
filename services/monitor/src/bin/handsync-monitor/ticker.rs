//! The browser tick: one frame from the aggregator, to JSON, into the watch every period; the
//! controller's deadline misses and loop times, the grasp's η and solve time and the count of
//! services up go to the monitor's metrics as it goes.

use handsync_bus::StatsRegistry;
use handsync_bus::metrics::{Gauge, MetricsRegistry};
use handsync_monitor::{Aggregator, Frame};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Gauges of what the monitor sees on the bus.
pub struct TickerMetrics {
    misses: Gauge,
    loop_us: Gauge,
    jitter_us: Gauge,
    eta: Gauge,
    solve_us: Gauge,
    up: Gauge,
    down: Gauge,
    frame_bytes: Gauge,
}

impl TickerMetrics {
    pub fn new(r: &MetricsRegistry) -> handsync_bus::BusResult<Self> {
        Ok(Self {
            misses: r.gauge(
                "handsync_monitor_controller_deadline_misses",
                "Deadline misses the controller reports (latest telemetry).",
            )?,
            loop_us: r.gauge(
                "handsync_monitor_controller_loop_us_max",
                "Largest controller compute time in the last tick, µs.",
            )?,
            jitter_us: r.gauge(
                "handsync_monitor_controller_jitter_us_max",
                "Largest controller period jitter in the last tick, µs.",
            )?,
            eta: r.gauge(
                "handsync_monitor_grasp_eta",
                "Latest grasp margin η (Eq. 15).",
            )?,
            solve_us: r.gauge(
                "handsync_monitor_grasp_solve_us",
                "Latest grasp LP solve time, µs.",
            )?,
            up: r.gauge("handsync_monitor_services_up", "Service instances up.")?,
            down: r.gauge(
                "handsync_monitor_services_down",
                "Service instances down or stale.",
            )?,
            frame_bytes: r.gauge(
                "handsync_monitor_frame_bytes",
                "Size of the last frame, bytes.",
            )?,
        })
    }

    fn record(&self, f: &Frame, bytes: usize) {
        if let Some(c) = &f.controller {
            self.misses.set(c.misses as f64);
            self.loop_us.set(c.loop_us_max);
            self.jitter_us.set(c.jitter_us_max);
        }
        if let Some(g) = &f.grasp {
            self.eta.set(g.eta);
            self.solve_us.set(g.solve_us);
        }
        let up = f
            .services
            .iter()
            .filter(|s| s.status == "up" || s.status == "degraded")
            .count();
        self.up.set(up as f64);
        self.down.set((f.services.len() - up) as f64);
        self.frame_bytes.set(bytes as f64);
    }
}

pub async fn run(
    agg: Arc<Mutex<Aggregator>>,
    stats: StatsRegistry,
    metrics: TickerMetrics,
    out: tokio::sync::watch::Sender<Arc<str>>,
    period: Duration,
) {
    let mut tick = tokio::time::interval(period);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    loop {
        tick.tick().await;
        let frame = match agg.lock() {
            Ok(mut a) => a.frame(Instant::now(), stats.total_dropped()),
            Err(_) => return,
        };
        match serde_json::to_string(&frame) {
            Ok(json) => {
                metrics.record(&frame, json.len());
                out.send_replace(Arc::from(json));
            }
            Err(e) => tracing::warn!("frame not serialisable: {e}"),
        }
    }
}
