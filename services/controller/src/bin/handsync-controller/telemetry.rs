//! Telemetry (non-real-time): reads the loop's telemetry slot at `--telemetry-hz`, publishes
//! ControllerTelemetry, prints a status line, and reports mode changes to health.

use std::time::Duration;

use handsync_bus::{ServiceState, SlotReader, TypedPublisher};
use handsync_controller::{LoopMode, LoopTelemetry};
use handsync_proto::v1 as pb;

use crate::convert;

/// Settings of the telemetry task.
pub struct Settings {
    pub rate_hz: f64,
    pub status_every_s: f64,
    pub controller: &'static str,
    /// Eq. 14's form ("authors", "printed"; empty for Passive-DS).
    pub adaptation: &'static str,
    /// κ* of Eq. 14 per joint (empty for Passive-DS).
    pub kappa_star: Vec<f64>,
}

/// Publishes until aborted.
pub async fn run(
    publisher: TypedPublisher<pb::ControllerTelemetry>,
    mut slot: SlotReader<LoopTelemetry>,
    settings: Settings,
    health: tokio::sync::mpsc::Sender<(ServiceState, String)>,
) {
    let rate = if settings.rate_hz.is_finite() && settings.rate_hz > 0.0 {
        settings.rate_hz
    } else {
        100.0
    };
    let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / rate));
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let status_every = (settings.status_every_s * rate).round() as u64;
    let mut n: u64 = 0;
    let mut last_mode = None;
    loop {
        tick.tick().await;
        n += 1;
        let (t, _) = slot.read();
        if last_mode != Some(t.mode) {
            last_mode = Some(t.mode);
            let report = match t.mode {
                LoopMode::Active => (ServiceState::Running, String::new()),
                LoopMode::Idle => (
                    ServiceState::Running,
                    "idle: no joint state or no plan yet".into(),
                ),
                LoopMode::SafeStop => (
                    ServiceState::Degraded,
                    "safe stop: joint state stale".into(),
                ),
            };
            tracing::info!(mode = ?t.mode, "controller mode");
            let _ = health.try_send(report);
        }
        if let Err(e) = publisher
            .put(convert::telemetry(
                &t,
                settings.controller,
                settings.adaptation,
                &settings.kappa_star,
            ))
            .await
        {
            tracing::debug!("telemetry publish failed: {e}");
        }
        if status_every > 0 && n.is_multiple_of(status_every) {
            print_status(&t);
        }
    }
}

fn print_status(t: &LoopTelemetry) {
    let h = &t.hand;
    let spread = h.alpha.iter().cloned().fold(f64::MIN, f64::max)
        - h.alpha.iter().cloned().fold(f64::MAX, f64::min);
    tracing::info!(
        "mode {:?} z^c {:.3} z^d {:.2} α [{:.3} {:.3} {:.3} {:.3}] (spread {:.3}) \
         |x−x^d| mm [{:.1} {:.1} {:.1} {:.1}] cycles {} misses {} loop {:.1} µs",
        t.mode,
        h.z_coupling,
        t.z_desired,
        h.alpha[0],
        h.alpha[1],
        h.alpha[2],
        h.alpha[3],
        spread,
        h.task_error[0] * 1e3,
        h.task_error[1] * 1e3,
        h.task_error[2] * 1e3,
        h.task_error[3] * 1e3,
        t.cycles,
        t.deadline_misses,
        t.loop_time_ns as f64 * 1e-3,
    );
}
