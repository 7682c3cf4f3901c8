//! The teacher's script: the phases of a finger-gaiting demonstration (Section VII-D,
//! Fig. 16 and 20) with their seeded variation of speed, amplitude and timing.
//!
//! Each rolling task is three phases:
//! 0. **contributing**: thumb and index stay fixed on the cuboid while it rolls by Δθ about
//!    its long axis (minimum-jerk profile); middle and ring support it, sliding on its face;
//! 1. **thumb updating**: the cuboid rests; the thumb releases, lifts and goes back to where it
//!    was in the hand before the roll, to a new contact; the others hold;
//! 2. **index updating**: the same for the index finger.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// What a phase of the script does (its ground-truth segment label is the discriminant).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TeacherPhase {
    /// Every finger in contact, rolling the object.
    Contributing = 0,
    /// The thumb re-positions; the others hold.
    ThumbUpdating = 1,
    /// The index re-positions; the others hold.
    IndexUpdating = 2,
}

impl TeacherPhase {
    /// The segment label of the phase.
    pub fn label(self) -> u32 {
        self as u32
    }

    /// The phase's name: `contributing`, `thumb updating`, `index updating`.
    pub fn name(self) -> &'static str {
        match self {
            TeacherPhase::Contributing => "contributing",
            TeacherPhase::ThumbUpdating => "thumb updating",
            TeacherPhase::IndexUpdating => "index updating",
        }
    }

    /// The finger (model order: index 0, middle 1, ring 2, thumb 3) that re-positions.
    pub fn updating_finger(self) -> Option<usize> {
        match self {
            TeacherPhase::Contributing => None,
            TeacherPhase::ThumbUpdating => Some(3),
            TeacherPhase::IndexUpdating => Some(0),
        }
    }
}

/// Seeded variation of the demonstrations (a person never repeats a motion exactly).
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptSettings {
    /// Seed of the variation.
    pub seed: u64,
    /// Rolling tasks in succession (each: contributing, thumb updating, index updating).
    pub tasks: usize,
    /// Roll per task Δθ, drawn per task within this range (degrees).
    pub step_deg: (f64, f64),
    /// Overall speed: every duration divided by a factor drawn once within this range.
    pub speed: (f64, f64),
    /// Contributing durations at speed 1, drawn per phase (s).
    pub contributing_s: (f64, f64),
    /// Updating durations at speed 1, drawn per phase (s).
    pub updating_s: (f64, f64),
    /// Fingertip press depth into the surface per phase and finger (m, model order), each
    /// scaled by a factor within ±`press_jitter`.
    pub press_m: [[f64; 4]; 3],
    /// Relative jitter of the press depths.
    pub press_jitter: f64,
}

impl Default for ScriptSettings {
    fn default() -> Self {
        Self {
            seed: 0,
            tasks: 4,
            step_deg: (16.0, 22.0),
            speed: (0.8, 1.25),
            contributing_s: (0.9, 1.3),
            updating_s: (0.45, 0.7),
            // contributing: thumb and index press hardest; updating: the holders press harder.
            press_m: [
                [0.0012, 0.0006, 0.0006, 0.0012],
                [0.0014, 0.0008, 0.0008, 0.0],
                [0.0, 0.0008, 0.0008, 0.0014],
            ],
            press_jitter: 0.1,
        }
    }
}

/// One phase of the script.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    /// What the phase does.
    pub kind: TeacherPhase,
    /// Rolling task, from 0.
    pub task: usize,
    /// Start time (s).
    pub start: f64,
    /// Duration (s).
    pub duration: f64,
    /// Roll of the object before the phase (rad).
    pub theta_start: f64,
    /// Roll during the phase (rad; 0 unless contributing).
    pub step: f64,
    /// Press depth per finger (m).
    pub press: [f64; 4],
}

/// The phases of one demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct Script {
    /// The phases in order.
    pub phases: Vec<Phase>,
}

fn draw(rng: &mut ChaCha8Rng, (lo, hi): (f64, f64)) -> f64 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

impl Script {
    /// The script drawn from `s` (the same settings, the same script).
    pub fn new(s: &ScriptSettings) -> Script {
        let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
        let speed = draw(&mut rng, s.speed).max(1e-3);
        let mut phases = Vec::with_capacity(3 * s.tasks);
        let (mut t, mut theta) = (0.0, 0.0);
        for task in 0..s.tasks.max(1) {
            let step = draw(&mut rng, s.step_deg).to_radians();
            for kind in [
                TeacherPhase::Contributing,
                TeacherPhase::ThumbUpdating,
                TeacherPhase::IndexUpdating,
            ] {
                let range = if kind == TeacherPhase::Contributing {
                    s.contributing_s
                } else {
                    s.updating_s
                };
                let duration = draw(&mut rng, range) / speed;
                let press = s.press_m[kind.label() as usize]
                    .map(|d| d * draw(&mut rng, (1.0 - s.press_jitter, 1.0 + s.press_jitter)));
                let roll = if kind == TeacherPhase::Contributing {
                    step
                } else {
                    0.0
                };
                phases.push(Phase {
                    kind,
                    task,
                    start: t,
                    duration,
                    theta_start: theta,
                    step: roll,
                    press,
                });
                t += duration;
                theta += roll;
            }
        }
        Script { phases }
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.phases.last().map_or(0.0, |p| p.start + p.duration)
    }

    /// The phase at time `t` (clamped to the script) and the progress through it, in [0, 1].
    pub fn locate(&self, t: f64) -> (usize, f64) {
        let k = self.phases.iter().rposition(|p| p.start <= t).unwrap_or(0);
        let p = &self.phases[k];
        (k, ((t - p.start) / p.duration).clamp(0.0, 1.0))
    }
}

/// Minimum-jerk profile 10s³ − 15s⁴ + 6s⁵.
pub fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phases_cycle_and_the_seed_varies_them() {
        let a = Script::new(&ScriptSettings::default());
        assert_eq!(a.phases.len(), 12);
        for (i, p) in a.phases.iter().enumerate() {
            assert_eq!(p.kind.label() as usize, i % 3);
            assert_eq!(p.task, i / 3);
        }
        let b = Script::new(&ScriptSettings {
            seed: 1,
            ..Default::default()
        });
        assert_ne!(a.duration(), b.duration());
        let total: f64 = a.phases.iter().map(|p| p.step).sum();
        assert!((4.0 * 16f64.to_radians()..4.0 * 22f64.to_radians()).contains(&total));
        assert_eq!(a.locate(-1.0), (0, 0.0));
        assert_eq!(a.locate(1e9).0, 11);
        let (k, s) = a.locate(a.phases[4].start + 0.5 * a.phases[4].duration);
        assert_eq!(k, 4);
        assert!((s - 0.5).abs() < 1e-9);
    }
}
