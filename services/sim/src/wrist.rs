//! The prescribed wrist motion (Section VII-B: the KUKA's last joint turns 90° clockwise while
//! the hand holds the object): a minimum-jerk profile between two angles.

/// Minimum-jerk move of the wrist angle from `from` to `to` over `[start, start + duration]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WristProfile {
    /// Start angle (rad).
    pub from: f64,
    /// End angle (rad).
    pub to: f64,
    /// Start time (s).
    pub start: f64,
    /// Duration (s).
    pub duration: f64,
}

/// 90° clockwise, seen from the fingertips looking back at the wrist: −π/2 about the palm z.
pub const QUARTER_TURN_CLOCKWISE: f64 = -std::f64::consts::FRAC_PI_2;

impl WristProfile {
    /// Hold `angle` forever.
    pub fn hold(angle: f64) -> WristProfile {
        WristProfile {
            from: angle,
            to: angle,
            start: 0.0,
            duration: 0.0,
        }
    }

    /// Angle at time `t`: 10s³ − 15s⁴ + 6s⁵ of the normalised time s (zero velocity and
    /// acceleration at both ends).
    pub fn angle(&self, t: f64) -> f64 {
        if self.duration <= 0.0 || t >= self.start + self.duration {
            return self.to;
        }
        if t <= self.start {
            return self.from;
        }
        let s = (t - self.start) / self.duration;
        let blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        self.from + (self.to - self.from) * blend
    }

    /// Whether the move is over at time `t` (s).
    pub fn finished(&self, t: f64) -> bool {
        t >= self.start + self.duration
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_jerk_is_smooth_and_reaches_the_target() {
        let p = WristProfile {
            from: 0.0,
            to: QUARTER_TURN_CLOCKWISE,
            start: 1.0,
            duration: 2.0,
        };
        assert_eq!(p.angle(0.5), 0.0);
        assert_eq!(p.angle(3.5), QUARTER_TURN_CLOCKWISE);
        assert!((p.angle(2.0) - QUARTER_TURN_CLOCKWISE / 2.0).abs() < 1e-12);
        let h = 1e-4;
        let v0 = (p.angle(1.0 + h) - p.angle(1.0)) / h;
        assert!(v0.abs() < 1e-6);
        let mut prev = p.angle(1.0);
        for k in 1..=200 {
            let a = p.angle(1.0 + k as f64 * 0.01);
            assert!(a <= prev + 1e-15, "not monotone");
            assert!((a - prev).abs() < 0.02);
            prev = a;
        }
        assert!(!p.finished(2.9) && p.finished(3.0));
    }
}
