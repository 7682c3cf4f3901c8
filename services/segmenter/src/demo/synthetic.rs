//! Synthetic, human-like finger-gaiting demonstrations of a cuboid (labelled **synthetic**:
//! kinematics generated here, not recorded), with known segment labels.
//!
//! The object (a 60 × 40 × 40 mm cuboid, slightly tilted, its centre drifting by ~1 mm as a
//! hand would) is rolled about its long axis by repeating three segments (Section VII-D,
//! Fig. 20):
//! 0. **contributing** — all fingertips stay fixed on the object while it rotates by Δθ
//!    (minimum-jerk profile); thumb and index press hardest;
//! 1. **thumb updating** — the object rests; the thumb releases (pressure ≈ 0), lifts ~1 cm
//!    and moves by +Δθ about the object axis (back to where it was in the world before the
//!    roll) to a new contact; index, middle and ring hold;
//! 2. **index updating** — the same for the index finger.
//!
//! Durations, rotation steps and pressure levels vary per cycle; motion capture (250 Hz) gets
//! position and orientation noise, pressures (50 Hz, starting 13 ms later) a slow grip
//! fluctuation and sensor noise.

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::format::{Demonstration, MocapSample, PressureSample};

/// Label of the contributing segment.
pub const CONTRIBUTING: usize = 0;
/// Label of the thumb-updating segment.
pub const THUMB_UPDATING: usize = 1;
/// Label of the index-updating segment.
pub const INDEX_UPDATING: usize = 2;
/// Names of the labels, by label.
pub const SEGMENT_NAMES: [&str; 3] = ["contributing", "thumb updating", "index updating"];

/// Generator settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SyntheticGaiting {
    /// Seed of every random choice.
    pub seed: u64,
    /// Gait cycles (each: contributing, thumb updating, index updating).
    pub cycles: usize,
    /// Motion-capture rate (Hz).
    pub mocap_rate_hz: f64,
    /// Pressure rate (Hz).
    pub pressure_rate_hz: f64,
    /// Standard deviation of motion-capture position noise (m).
    pub position_noise_m: f64,
    /// Standard deviation of orientation noise (rad, per axis).
    pub orientation_noise_rad: f64,
    /// Standard deviation of pressure noise (kPa).
    pub pressure_noise_kpa: f64,
}

impl Default for SyntheticGaiting {
    fn default() -> Self {
        Self {
            seed: 1,
            cycles: 4,
            mocap_rate_hz: 250.0,
            pressure_rate_hz: 50.0,
            position_noise_m: 2e-4,
            orientation_noise_rad: 2e-3,
            pressure_noise_kpa: 0.3,
        }
    }
}

struct Phase {
    label: usize,
    start: f64,
    duration: f64,
    /// Rotation of the preceding/current contributing step (rad).
    step: f64,
    pressure: [f64; 4],
}

fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

fn rot_x(p: [f64; 3], phi: f64) -> [f64; 3] {
    let (s, c) = phi.sin_cos();
    [p[0], c * p[1] - s * p[2], s * p[1] + c * p[2]]
}

/// Moves `p` by +step·s about the object's x axis — undoing, in the world, the object's
/// −step roll — lifted radially by up to 10 mm on the way.
fn updating_path(p: [f64; 3], step: f64, s: f64) -> [f64; 3] {
    let q = rot_x(p, step * s);
    let r = (q[1] * q[1] + q[2] * q[2]).sqrt().max(1e-9);
    let lift = 0.010 * (std::f64::consts::PI * s).sin();
    [q[0], q[1] * (1.0 + lift / r), q[2] * (1.0 + lift / r)]
}

impl SyntheticGaiting {
    /// Nominal fingertip contact points in the object frame (m): thumb and index on opposite
    /// side faces, middle beside the index, ring under the object.
    pub const CONTACTS: [[f64; 3]; 4] = [
        [0.005, -0.028, 0.0],
        [0.010, 0.028, 0.004],
        [-0.012, 0.028, -0.004],
        [-0.022, 0.008, -0.028],
    ];

    /// Generates one labelled synthetic demonstration named `name`.
    pub fn generate(&self, name: &str) -> Demonstration {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut phases = Vec::new();
        let mut t = 0.0;
        for _ in 0..self.cycles.max(1) {
            let step = rng.random_range(0.30..0.42);
            let jitter =
                |rng: &mut ChaCha8Rng, p: [f64; 4]| p.map(|v| v * rng.random_range(0.95..1.05));
            for (label, lo, hi, pressure) in [
                (CONTRIBUTING, 0.9, 1.3, [14.0, 14.0, 6.0, 6.0]),
                (THUMB_UPDATING, 0.45, 0.7, [0.2, 17.0, 8.0, 8.0]),
                (INDEX_UPDATING, 0.45, 0.7, [17.0, 0.2, 8.0, 8.0]),
            ] {
                let duration = rng.random_range(lo..hi);
                let pressure = jitter(&mut rng, pressure);
                phases.push(Phase {
                    label,
                    start: t,
                    duration,
                    step,
                    pressure,
                });
                t += duration;
            }
        }
        let total = t;
        let tilt = UnitQuaternion::from_euler_angles(0.05, -0.08, 0.3);
        let pos_noise = noise(self.position_noise_m);
        let rot_noise = noise(self.orientation_noise_rad);
        let pr_noise = noise(self.pressure_noise_kpa);

        // Motion capture.
        let n = (total * self.mocap_rate_hz).floor() as usize;
        let mut mocap = Vec::with_capacity(n);
        let mut theta = 0.0;
        let mut contacts = Self::CONTACTS;
        let mut phase = 0;
        for i in 0..n {
            let t = i as f64 / self.mocap_rate_hz;
            while phase + 1 < phases.len() && t >= phases[phase + 1].start {
                // Commit the finished phase's end state.
                let p = &phases[phase];
                match p.label {
                    CONTRIBUTING => theta += p.step,
                    THUMB_UPDATING => contacts[0] = updating_path(contacts[0], p.step, 1.0),
                    _ => contacts[1] = updating_path(contacts[1], p.step, 1.0),
                }
                phase += 1;
            }
            let p = &phases[phase];
            let s = min_jerk((t - p.start) / p.duration);
            let mut tips = contacts;
            let mut angle = theta;
            match p.label {
                CONTRIBUTING => angle += p.step * s,
                THUMB_UPDATING => tips[0] = updating_path(contacts[0], p.step, s),
                _ => tips[1] = updating_path(contacts[1], p.step, s),
            }
            let two_pi = std::f64::consts::TAU;
            let centre = Vector3::new(
                0.001 * (two_pi * 0.3 * t).sin(),
                0.001 * (two_pi * 0.2 * t).cos(),
                0.10 + 0.001 * (two_pi * 0.25 * t + 1.0).sin(),
            );
            // Clockwise roll about the object's long (x) axis.
            let rotation = tilt * UnitQuaternion::from_euler_angles(-angle, 0.0, 0.0);
            let mut fingertips = [[0.0; 3]; 4];
            for (f, tip) in tips.iter().enumerate() {
                let w = centre + rotation * Vector3::new(tip[0], tip[1], tip[2]);
                for k in 0..3 {
                    fingertips[f][k] = w[k] + pos_noise.sample(&mut rng);
                }
            }
            let noisy = rotation
                * UnitQuaternion::from_euler_angles(
                    rot_noise.sample(&mut rng),
                    rot_noise.sample(&mut rng),
                    rot_noise.sample(&mut rng),
                );
            let q = noisy.quaternion();
            mocap.push(MocapSample {
                t,
                object_position: [
                    centre.x + pos_noise.sample(&mut rng),
                    centre.y + pos_noise.sample(&mut rng),
                    centre.z + pos_noise.sample(&mut rng),
                ],
                object_orientation: [q.w, q.i, q.j, q.k],
                fingertips,
                label: Some(p.label),
            });
        }

        // Pressures: phase levels with 40 ms ramps between them, a slow grip fluctuation
        // (AR(1), 150 ms correlation time, 8 % of the level) and sensor noise.
        let offset = 0.013;
        let phi = (-1.0 / (self.pressure_rate_hz * 0.15)).exp();
        let innovation = noise((1.0 - phi * phi).sqrt());
        let mut grip = [0.0f64; 4];
        let m = ((total - offset) * self.pressure_rate_hz).floor() as usize;
        let mut pressure = Vec::with_capacity(m);
        let mut phase = 0;
        for i in 0..m {
            let t = offset + i as f64 / self.pressure_rate_hz;
            while phase + 1 < phases.len() && t >= phases[phase + 1].start {
                phase += 1;
            }
            let cur = phases[phase].pressure;
            let prev = if phase > 0 {
                phases[phase - 1].pressure
            } else {
                cur
            };
            let w = ((t - phases[phase].start) / 0.04).clamp(0.0, 1.0);
            let mut p = [0.0; 4];
            for f in 0..4 {
                grip[f] = phi * grip[f] + innovation.sample(&mut rng);
                let level = prev[f] + (cur[f] - prev[f]) * w;
                p[f] = (level * (1.0 + 0.08 * grip[f]) + pr_noise.sample(&mut rng)).max(0.0);
            }
            pressure.push(PressureSample { t, pressure: p });
        }
        Demonstration {
            name: name.to_string(),
            mocap,
            pressure,
        }
    }
}

/// A zero-mean normal with standard deviation `sd` (0 for invalid values).
fn noise(sd: f64) -> Normal<f64> {
    let sd = if sd.is_finite() && sd > 0.0 { sd } else { 0.0 };
    // A finite, non-negative standard deviation is always accepted.
    Normal::new(0.0, sd).unwrap_or_else(|_| unreachable!("finite non-negative sd"))
}
