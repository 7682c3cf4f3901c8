//! SYNTHETIC training data from the hand crate's BioTac forward model
//! ([`handsync_hand::biotac::BiotacModel`], the same model the sim publishes): NOT a real sensor.
//! Each sample presses a random point of the fingertip capsule's palmar half along its outward
//! surface normal with a random force and some shear; the label is that normal in the fingertip
//! frame (pointing out of the fingertip, towards the object). Electrodes are centred by the
//! model's resting values, as the real recording's are centred per trial.

use nalgebra::{Unit, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use handsync_hand::biotac::{BiotacContact, BiotacModel, BiotacParams};
use handsync_hand::{Finger, FingertipCapsule, HandModel};

use super::{Dataset, Sample};
use crate::dataset::csv_file::sha256_hex;
use crate::{ELECTRODE_COUNT, TactileError};

/// Generator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SyntheticOptions {
    /// Number of samples.
    pub samples: usize,
    /// Seed of the contacts and the sensor noise.
    pub seed: u64,
    /// Normal force range (N).
    pub force_range: (f64, f64),
    /// Largest tangential/normal force ratio (shear).
    pub max_shear_ratio: f64,
    /// Smallest cosine between the contact normal and the palmar direction (+x of the fingertip).
    pub min_palmar_cos: f64,
}

impl Default for SyntheticOptions {
    fn default() -> Self {
        SyntheticOptions {
            samples: 4000,
            seed: 1,
            force_range: (0.3, 3.0),
            max_shear_ratio: 0.3,
            min_palmar_cos: -0.2,
        }
    }
}

/// A surface point of the capsule and its outward normal, drawn on the palmar side.
fn surface_point(
    capsule: &FingertipCapsule,
    palmar: &Vector3<f64>,
    min_cos: f64,
    rng: &mut ChaCha8Rng,
) -> (Vector3<f64>, Vector3<f64>) {
    let axis = capsule.axis.into_inner();
    loop {
        // a uniformly random direction; on the cylinder when its axial part is ≤ 0, else on the
        // distal hemisphere
        let d = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        let Some(d) = Unit::try_new(d, 1e-6) else {
            continue;
        };
        if d.norm() > 1.0 || d.dot(palmar) < min_cos {
            continue;
        }
        let along = d.dot(&axis);
        if along > 0.0 {
            let n = d.into_inner();
            return (
                capsule.center + axis * capsule.half_length + n * capsule.radius,
                n,
            );
        }
        let radial = d.into_inner() - axis * along;
        let Some(n) = Unit::try_new(radial, 1e-6) else {
            continue;
        };
        let s = rng.random_range(-capsule.half_length..capsule.half_length);
        return (
            capsule.center + axis * s + n.into_inner() * capsule.radius,
            n.into_inner(),
        );
    }
}

/// `options.samples` SYNTHETIC samples, cycling over the four fingertips of `hand`.
pub fn synthetic_dataset(
    hand: &HandModel,
    params: BiotacParams,
    options: SyntheticOptions,
) -> Result<Dataset, TactileError> {
    let (f_lo, f_hi) = options.force_range;
    if !(f_lo.is_finite() && f_hi.is_finite() && 0.0 < f_lo && f_lo < f_hi) {
        return Err(TactileError::Invalid(format!(
            "force range ({f_lo}, {f_hi}) must satisfy 0 < lo < hi"
        )));
    }
    let palmar = Vector3::x();
    let mut sensors: Vec<(FingertipCapsule, BiotacModel)> = Finger::ALL
        .iter()
        .enumerate()
        .map(|(i, &f)| {
            let capsule = hand.fingertip_capsule(f);
            let model = BiotacModel::new(capsule, palmar, params, options.seed ^ (i as u64 + 1));
            (capsule, model)
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut samples = Vec::with_capacity(options.samples);
    for k in 0..options.samples {
        let (capsule, model) = &mut sensors[k % Finger::ALL.len()];
        let (point, normal) = surface_point(capsule, &palmar, options.min_palmar_cos, &mut rng);
        let force_n = rng.random_range(f_lo..f_hi);
        // shear: a random in-plane direction
        let t = normal.cross(&Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ));
        let shear = if t.norm() > 1e-6 {
            t.normalize() * force_n * rng.random_range(0.0..options.max_shear_ratio)
        } else {
            Vector3::zeros()
        };
        let contact = BiotacContact {
            point,
            normal,
            force: -normal * force_n + shear,
        };
        let reading = model
            .read(Some(&contact))
            .map_err(|e| TactileError::Invalid(e.to_string()))?;
        let rest = model.baselines();
        let mut electrodes = [0f32; ELECTRODE_COUNT];
        for i in 0..ELECTRODE_COUNT {
            electrodes[i] = (reading.electrodes[i] - rest[i]) as f32;
        }
        samples.push(Sample {
            electrodes,
            normal: [normal.x as f32, normal.y as f32, normal.z as f32],
        });
    }
    let description = format!("SYNTHETIC BioTac model {params:?} {options:?}");
    Ok(Dataset {
        samples,
        sha256: sha256_hex(description.as_bytes()),
        source: description,
        synthetic: true,
        skipped: Vec::new(),
    })
}
