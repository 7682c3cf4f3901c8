//! The synthetic forward model itself (see the module docs: SYNTHETIC, not a calibration).

use nalgebra::{Unit, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use thiserror::Error;

use super::layout::{ELECTRODE_COUNT, ElectrodeLayout};
use crate::model::FingertipCapsule;

/// Coefficients of the synthetic model (raw counts, newtons, metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiotacParams {
    /// Resting impedance of electrode 0; electrode `i` rests at `baseline + baseline_spread·((7i) mod 11 − 5)`.
    pub baseline: f64,
    /// The spread of the resting impedances (see `baseline`).
    pub baseline_spread: f64,
    /// Impedance change per newton of normal force at the contact point (counts/N).
    pub normal_gain: f64,
    /// Impedance change per newton of tangential force, signed by the electrode's side (counts/N).
    pub shear_gain: f64,
    /// Width σ of the Gaussian spatial weight (m).
    pub spatial_sigma: f64,
    /// Saturation amplitude A of ρ − ρ₀ = A·tanh(Δ/A) (counts).
    pub saturation: f64,
    /// Fluid pressure at rest (counts).
    pub pressure_baseline: f64,
    /// Fluid pressure gain per newton of normal force (counts/N).
    pub pressure_gain: f64,
    /// Saturation of the fluid pressure (counts).
    pub pressure_saturation: f64,
    /// Standard deviation of the additive Gaussian noise on each electrode (counts).
    pub electrode_noise: f64,
    /// Standard deviation of the additive Gaussian noise on the pressure (counts).
    pub pressure_noise: f64,
}

impl Default for BiotacParams {
    fn default() -> Self {
        BiotacParams {
            baseline: 3000.0,
            baseline_spread: 40.0,
            normal_gain: 250.0,
            shear_gain: 120.0,
            spatial_sigma: 0.007,
            saturation: 900.0,
            pressure_baseline: 1800.0,
            pressure_gain: 120.0,
            pressure_saturation: 1500.0,
            electrode_noise: 3.0,
            pressure_noise: 2.0,
        }
    }
}

/// A contact on the fingertip, in the fingertip frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiotacContact {
    /// Contact point (m). Projected onto the capsule surface by the model.
    pub point: Vector3<f64>,
    /// Contact normal, unit, pointing out of the fingertip (towards the object).
    pub normal: Vector3<f64>,
    /// Force the object exerts on the fingertip (N); pressing in means `force · normal < 0`.
    pub force: Vector3<f64>,
}

/// One synthetic frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiotacReading {
    /// 19 electrode impedances ρ (raw counts).
    pub electrodes: [f64; ELECTRODE_COUNT],
    /// Fluid pressure (raw counts).
    pub pressure: f64,
}

/// Bad input to the synthetic model.
#[derive(Debug, Error, PartialEq)]
pub enum BiotacError {
    /// A contact quantity (named) is NaN or infinite.
    #[error("contact {0} is not finite")]
    NonFinite(&'static str),
    /// The contact normal has zero length.
    #[error("contact normal has zero length")]
    ZeroNormal,
}

/// The synthetic BioTac of one fingertip, with its own noise stream.
#[derive(Debug, Clone)]
pub struct BiotacModel {
    layout: ElectrodeLayout,
    capsule: FingertipCapsule,
    params: BiotacParams,
    baselines: [f64; ELECTRODE_COUNT],
    rng: ChaCha8Rng,
}

impl BiotacModel {
    /// A sensor on `capsule` (fingertip frame), palmar side along `palmar`, noise seeded by `seed`.
    pub fn new(
        capsule: FingertipCapsule,
        palmar: Vector3<f64>,
        params: BiotacParams,
        seed: u64,
    ) -> BiotacModel {
        let layout = ElectrodeLayout::on_capsule(&capsule, &palmar);
        let mut baselines = [0.0; ELECTRODE_COUNT];
        for (i, b) in baselines.iter_mut().enumerate() {
            *b = params.baseline + params.baseline_spread * (((7 * i) % 11) as f64 - 5.0);
        }
        BiotacModel {
            layout,
            capsule,
            params,
            baselines,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The electrodes' positions and normals.
    pub fn layout(&self) -> &ElectrodeLayout {
        &self.layout
    }

    /// The model's coefficients.
    pub fn params(&self) -> &BiotacParams {
        &self.params
    }

    /// Resting readings (no contact, no noise).
    pub fn baselines(&self) -> [f64; ELECTRODE_COUNT] {
        self.baselines
    }

    /// Closest point on the capsule surface to `p`.
    fn project_on_surface(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let axis = self.capsule.axis.into_inner();
        let rel = p - self.capsule.center;
        let s = rel
            .dot(&axis)
            .clamp(-self.capsule.half_length, self.capsule.half_length);
        let on_axis = self.capsule.center + axis * s;
        let radial = p - on_axis;
        let n = radial.norm();
        if n < 1e-12 {
            on_axis + self.layout.electrodes[0].normal.into_inner() * self.capsule.radius
        } else {
            on_axis + radial * (self.capsule.radius / n)
        }
    }

    /// The noise-free reading for a contact (`None`: no contact). Pure.
    pub fn expected(&self, contact: Option<&BiotacContact>) -> Result<BiotacReading, BiotacError> {
        let p = &self.params;
        let mut electrodes = self.baselines;
        let mut pressure = p.pressure_baseline;
        let Some(c) = contact else {
            return Ok(BiotacReading {
                electrodes,
                pressure,
            });
        };
        for (v, name) in [
            (&c.point, "point"),
            (&c.normal, "normal"),
            (&c.force, "force"),
        ] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(BiotacError::NonFinite(name));
            }
        }
        let normal = Unit::try_new(c.normal, 1e-12)
            .ok_or(BiotacError::ZeroNormal)?
            .into_inner();
        let point = self.project_on_surface(&c.point);
        let normal_force = (-c.force.dot(&normal)).max(0.0);
        // f − (f·n) n: the part of the force in the contact plane
        let tangential = c.force - normal * c.force.dot(&normal);
        let two_sigma2 = 2.0 * p.spatial_sigma * p.spatial_sigma;
        for (i, e) in self.layout.electrodes.iter().enumerate() {
            let offset = e.position - point;
            let weight = (-offset.norm_squared() / two_sigma2).exp();
            let facing = 0.5 * (1.0 + e.normal.dot(&normal));
            let in_plane = offset - normal * offset.dot(&normal);
            // fluid is pushed downstream of the shear: signed by the electrode's side
            let side = in_plane.dot(&tangential) / (in_plane.norm() + p.spatial_sigma);
            let delta = p.normal_gain * normal_force * weight * (0.5 + 0.5 * facing)
                + p.shear_gain * side * weight;
            electrodes[i] += p.saturation * (delta / p.saturation).tanh();
        }
        pressure +=
            p.pressure_saturation * (p.pressure_gain * normal_force / p.pressure_saturation).tanh();
        Ok(BiotacReading {
            electrodes,
            pressure,
        })
    }

    /// A noisy reading: [`BiotacModel::expected`] plus seeded Gaussian noise.
    pub fn read(&mut self, contact: Option<&BiotacContact>) -> Result<BiotacReading, BiotacError> {
        let mut reading = self.expected(contact)?;
        for e in reading.electrodes.iter_mut() {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            *e += self.params.electrode_noise * z;
        }
        let z: f64 = StandardNormal.sample(&mut self.rng);
        reading.pressure += self.params.pressure_noise * z;
        Ok(reading)
    }
}
