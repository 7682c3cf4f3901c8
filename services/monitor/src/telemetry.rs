//! Controller telemetry (≥ 100 Hz) reduced to one [`ControllerView`] per browser tick: the
//! latest values, plus the tick's largest tracking error, compute time and jitter and the
//! deadline misses it added, so downsampling hides no spike.

use crate::frame::{ControllerView, FingerView};
use handsync_proto::v1::{ControlMode, ControllerTelemetry, Finger};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// Index of a finger in the arrays of a frame (ff, mf, rf, th).
pub fn finger_index(f: i32) -> Option<usize> {
    // The wire's values are 1..=4 in that order (FINGER_UNSPECIFIED = 0).
    Finger::named(f).map(|f| f as usize - 1)
}

fn mode_name(m: i32) -> &'static str {
    match ControlMode::try_from(m) {
        Ok(ControlMode::Active) => "active",
        Ok(ControlMode::SafeStop) => "safe-stop",
        Ok(ControlMode::Idle) => "idle",
        _ => "unspecified",
    }
}

/// The telemetry folded since the last tick.
#[derive(Debug, Default)]
pub struct TelemetryWindow {
    latest: Option<(ControllerTelemetry, Instant)>,
    samples: u32,
    err_max: [f64; 4],
    loop_max: f64,
    jitter_max: f64,
    misses_at_tick: Option<u64>,
    arrivals: VecDeque<Instant>,
}

impl TelemetryWindow {
    /// Folds one message in.
    pub fn push(&mut self, t: ControllerTelemetry, now: Instant) {
        self.samples += 1;
        for f in &t.fingers {
            if let Some(i) = finger_index(f.finger) {
                self.err_max[i] = self.err_max[i].max(f.tracking_error);
            }
        }
        self.loop_max = self.loop_max.max(t.loop_time_us);
        self.jitter_max = self.jitter_max.max(t.period_jitter_us);
        if self.misses_at_tick.is_none() {
            // First message ever: misses before the monitor came are not "new".
            self.misses_at_tick = Some(t.deadline_misses);
        }
        self.arrivals.push_back(now);
        while self
            .arrivals
            .front()
            .is_some_and(|a| now.duration_since(*a) > Duration::from_secs(1))
        {
            self.arrivals.pop_front();
        }
        self.latest = Some((t, now));
    }

    /// The view of this tick (`None` before any telemetry), and a fresh window.
    pub fn tick(&mut self, now: Instant) -> Option<ControllerView> {
        let (t, at) = self.latest.as_ref()?;
        let mut fingers = vec![FingerView::default(); 4];
        for f in &t.fingers {
            if let Some(i) = finger_index(f.finger) {
                fingers[i] = FingerView {
                    err: f.tracking_error,
                    err_max: if self.samples > 0 {
                        self.err_max[i]
                    } else {
                        f.tracking_error
                    },
                    alpha: f.alpha,
                    z: f.z,
                    tau: f.torque.clone(),
                    kappa: f.stiffness.clone(),
                    coupled: f.coupled,
                };
            }
        }
        let before = self.misses_at_tick.unwrap_or(t.deadline_misses);
        let rate_hz = match (self.arrivals.front(), self.arrivals.back()) {
            (Some(a), Some(b)) if self.arrivals.len() > 1 && b > a => {
                (self.arrivals.len() - 1) as f64 / b.duration_since(*a).as_secs_f64()
            }
            _ => 0.0,
        };
        let view = ControllerView {
            source: t
                .header
                .as_ref()
                .map(|h| h.source.clone())
                .unwrap_or_default(),
            law: t.controller.clone(),
            kappa_star: t.kappa_star.clone(),
            mode: mode_name(t.mode).to_string(),
            zc: t.z_coupling,
            zd: t.z_desired,
            loop_us: t.loop_time_us,
            loop_us_max: if self.samples > 0 {
                self.loop_max
            } else {
                t.loop_time_us
            },
            jitter_us: t.period_jitter_us,
            jitter_us_max: if self.samples > 0 {
                self.jitter_max
            } else {
                t.period_jitter_us
            },
            misses: t.deadline_misses,
            misses_new: t.deadline_misses.saturating_sub(before),
            cycles: t.cycles,
            samples: self.samples,
            rate_hz,
            age_s: now.saturating_duration_since(*at).as_secs_f64(),
            fingers,
        };
        self.misses_at_tick = Some(t.deadline_misses);
        self.samples = 0;
        self.err_max = [0.0; 4];
        self.loop_max = 0.0;
        self.jitter_max = 0.0;
        Some(view)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handsync_proto::v1::FingerTelemetry;

    fn telemetry(err: f64, jitter: f64, misses: u64) -> ControllerTelemetry {
        ControllerTelemetry {
            z_coupling: 0.4,
            z_desired: 1.0,
            fingers: [Finger::Thumb, Finger::Index]
                .iter()
                .map(|f| FingerTelemetry {
                    finger: *f as i32,
                    alpha: 0.5,
                    tracking_error: err,
                    torque: vec![0.1, 0.2, 0.3, 0.4],
                    stiffness: vec![0.15, 0.1, 0.05, 0.01],
                    ..Default::default()
                })
                .collect(),
            loop_time_us: 50.0,
            period_jitter_us: jitter,
            deadline_misses: misses,
            mode: ControlMode::Active as i32,
            controller: "coupled-adaptive".into(),
            ..Default::default()
        }
    }

    #[test]
    fn a_tick_keeps_the_spikes_of_its_window() {
        let mut w = TelemetryWindow::default();
        let t0 = Instant::now();
        assert!(w.tick(t0).is_none(), "no view before telemetry");
        w.push(telemetry(0.002, 10.0, 5), t0);
        w.push(telemetry(0.009, 400.0, 6), t0 + Duration::from_millis(5));
        w.push(telemetry(0.003, 20.0, 7), t0 + Duration::from_millis(10));
        let v = w.tick(t0 + Duration::from_millis(50)).unwrap();
        assert_eq!(v.samples, 3);
        assert_eq!(v.fingers[0].err, 0.003, "latest");
        assert_eq!(v.fingers[0].err_max, 0.009, "the spike survives");
        assert_eq!(v.fingers[3].err_max, 0.009, "thumb lands in slot 3");
        assert_eq!(v.fingers[1], FingerView::default(), "middle not reported");
        assert_eq!(v.jitter_us_max, 400.0);
        assert_eq!(v.jitter_us, 20.0);
        assert_eq!((v.misses, v.misses_new), (7, 2));
        assert_eq!(v.mode, "active");
        assert!((v.rate_hz - 200.0).abs() < 1e-6, "{}", v.rate_hz);
        assert!((v.age_s - 0.040).abs() < 1e-9);

        // Next tick with no new telemetry: the latest values, an empty window.
        let v = w.tick(t0 + Duration::from_millis(100)).unwrap();
        assert_eq!(v.samples, 0);
        assert_eq!(v.misses_new, 0);
        assert_eq!(v.fingers[0].err_max, 0.003);
    }

    #[test]
    fn unknown_fingers_are_ignored() {
        let mut w = TelemetryWindow::default();
        let mut t = telemetry(0.001, 0.0, 0);
        t.fingers[0].finger = 42;
        w.push(t, Instant::now());
        let v = w.tick(Instant::now()).unwrap();
        assert_eq!(v.fingers[0].err, 0.001);
        assert_eq!(v.fingers[3], FingerView::default());
    }
}
