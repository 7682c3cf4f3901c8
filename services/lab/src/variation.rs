//! How replicates differ: seeded variation of what a real trial varies — where the object is
//! handed over (a few mm, a few degrees), when, its mass properties within a stated
//! tolerance, and the sensor noise (the sim's `--seed`).
//!
//! A replicate's variation depends on the base seed, the experiment, the object, the task
//! and the attempt number only, not on the controller: the adaptive controller and
//! Passive-DS see the same replicates.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::protocol::{Experiment, InHandTask, LabObject, Protocol};

/// Largest offset of the object's start position per palm axis (m).
pub const POSITION_TOLERANCE_M: f64 = 0.002;
/// Largest extra turn of the object's start orientation about each palm axis (degrees).
pub const ROTATION_TOLERANCE_DEG: f64 = 2.0;
/// Largest shift of the hand-over time (s).
pub const HAND_OVER_TOLERANCE_S: f64 = 0.3;
/// Mass properties within ±5 % of the documented object.
pub const MASS_TOLERANCE: f64 = 0.05;

/// One replicate's variation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variation {
    /// Added to the scene's start position (palm frame, m).
    pub position_offset: [f64; 3],
    /// Rotation vector (degrees, palm axes) turning the scene's start orientation.
    pub rotation_deg: [f64; 3],
    /// The sim's `--release-after` (s).
    pub release_after: f64,
    /// The sim's `--mass-scale`.
    pub mass_scale: f64,
    /// The sim's `--seed` (synthetic BioTac noise).
    pub sim_seed: u64,
}

impl Variation {
    /// The variation of attempt `attempt` (1-based) of `object` (and `task`) in
    /// `experiment`, from `seed`.
    pub fn draw(
        seed: u64,
        experiment: Experiment,
        object: LabObject,
        task: Option<InHandTask>,
        attempt: u32,
        protocol: &Protocol,
    ) -> Variation {
        let mut h = splitmix(seed);
        for part in [
            experiment as u64,
            object as u64,
            task.map_or(99, |t| t as u64),
            u64::from(attempt),
        ] {
            h = splitmix(h ^ part);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(h);
        let mut sym = |a: f64| rng.random_range(-a..=a);
        let position_offset = [
            sym(POSITION_TOLERANCE_M),
            sym(POSITION_TOLERANCE_M),
            sym(POSITION_TOLERANCE_M),
        ];
        let rotation_deg = [
            sym(ROTATION_TOLERANCE_DEG),
            sym(ROTATION_TOLERANCE_DEG),
            sym(ROTATION_TOLERANCE_DEG),
        ];
        let release_after = (protocol.release_after + sym(HAND_OVER_TOLERANCE_S)).max(0.5);
        let mass_scale = 1.0 + sym(MASS_TOLERANCE);
        Variation {
            position_offset,
            rotation_deg,
            release_after,
            mass_scale,
            sim_seed: h >> 1,
        }
    }

    /// The nominal trial (no variation), for the demo and checks.
    pub fn nominal(protocol: &Protocol) -> Variation {
        Variation {
            position_offset: [0.0; 3],
            rotation_deg: [0.0; 3],
            release_after: protocol.release_after,
            mass_scale: 1.0,
            sim_seed: 0,
        }
    }
}

/// SplitMix64's finaliser: a well-mixed 64-bit hash step.
fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_reproducible_distinct_and_within_tolerance() {
        let p = Protocol::full();
        let e = Experiment::WristRotation;
        let a = Variation::draw(7, e, LabObject::Cuboid, None, 1, &p);
        assert_eq!(a, Variation::draw(7, e, LabObject::Cuboid, None, 1, &p));
        assert_ne!(a, Variation::draw(7, e, LabObject::Cuboid, None, 2, &p));
        assert_ne!(a, Variation::draw(8, e, LabObject::Cuboid, None, 1, &p));
        assert_ne!(a, Variation::draw(7, e, LabObject::Ring, None, 1, &p));
        for attempt in 1..200 {
            let v = Variation::draw(1, e, LabObject::Glass, None, attempt, &p);
            assert!(
                v.position_offset
                    .iter()
                    .all(|d| d.abs() <= POSITION_TOLERANCE_M)
            );
            assert!(
                v.rotation_deg
                    .iter()
                    .all(|d| d.abs() <= ROTATION_TOLERANCE_DEG)
            );
            assert!((v.release_after - p.release_after).abs() <= HAND_OVER_TOLERANCE_S);
            assert!((v.mass_scale - 1.0).abs() <= MASS_TOLERANCE);
        }
    }
}
