//! The per-finger pipeline of the tactile service, with no bus: check the raw frame, tare,
//! detect contact from the fluid pressure, run f_NN and apply Eq. 28.
//!
//! Tare: BioTac readings are used relative to their resting values. The rests start from the
//! model's metadata when it has them (synthetic model: the forward model's baselines) or else
//! from the first accepted frame (assumed to be out of contact), and follow slow drift while
//! the finger is out of contact (exponential average, rate [`EstimatorConfig::tare_rate`]).
//! Contact: pressure − resting pressure > [`EstimatorConfig::contact_threshold`].

use nalgebra::{SVector, Unit, Vector3};

use handsync_hand::{Finger, HandModel, NUM_FINGERS};

use crate::ELECTRODE_COUNT;
use crate::frame::{ContactFrameEstimate, contact_frame_in_palm};
use crate::network::NormalModel;

/// Settings of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorConfig {
    /// Pressure rise over rest (raw units) above which the finger is in contact.
    pub contact_threshold: f64,
    /// Accepted range of raw electrode values (the BioTac's 12-bit ADC: 0..4095).
    pub electrode_range: (f64, f64),
    /// Rate of the resting-value average while out of contact (0 freezes the tare).
    pub tare_rate: f64,
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        EstimatorConfig {
            contact_threshold: 20.0,
            electrode_range: (0.0, 4095.0),
            tare_rate: 0.05,
        }
    }
}

/// Why a frame was rejected (the service counts these).
#[derive(Debug, Clone, PartialEq)]
pub enum Rejection {
    /// Not 19 electrode values (the count given).
    WrongSize(usize),
    /// A NaN or infinite value.
    NonFinite {
        /// The electrode, or `None` for the pressure.
        electrode: Option<usize>,
    },
    /// An electrode value outside the configured range.
    OutOfRange {
        /// The electrode.
        electrode: usize,
        /// Its value.
        value: f64,
    },
    /// f_NN failed on the frame.
    Model(String),
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rejection::WrongSize(n) => write!(f, "{n} electrodes, expected {ELECTRODE_COUNT}"),
            Rejection::NonFinite { electrode: Some(i) } => write!(f, "electrode {i} not finite"),
            Rejection::NonFinite { electrode: None } => write!(f, "pressure not finite"),
            Rejection::OutOfRange { electrode, value } => {
                write!(f, "electrode {electrode} = {value} out of range")
            }
            Rejection::Model(m) => write!(f, "model: {m}"),
        }
    }
}

/// The outcome for one accepted frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ContactEstimate {
    /// The pressure did not rise enough over rest: no contact.
    NoContact,
    /// A contact, its frame from f_NN(ρ) and the fingertip's pose.
    InContact {
        /// {C_i} in the palm frame (Eq. 28).
        frame: ContactFrameEstimate,
        /// f_NN(ρ) in the fingertip frame.
        normal_fingertip: Unit<Vector3<f64>>,
        /// Pressure over rest (raw units).
        pressure_rise: f64,
    },
}

#[derive(Debug, Clone, Copy)]
struct Tare {
    electrodes: Option<[f64; ELECTRODE_COUNT]>,
    pressure: Option<f64>,
}

/// Electrodes → contact frame for the four fingers.
pub struct ContactEstimator {
    model: Box<dyn NormalModel + Send>,
    hand: HandModel,
    config: EstimatorConfig,
    tare: [Tare; NUM_FINGERS],
    input: [f32; ELECTRODE_COUNT],
}

impl ContactEstimator {
    /// An estimator around `model` (f_NN) and `hand` (the fingertip poses); the rest
    /// electrodes and pressure, when given, tare every finger from the start.
    pub fn new(
        model: Box<dyn NormalModel + Send>,
        hand: HandModel,
        config: EstimatorConfig,
        electrode_rest: Option<[f64; ELECTRODE_COUNT]>,
        pressure_rest: Option<f64>,
    ) -> ContactEstimator {
        ContactEstimator {
            model,
            hand,
            config,
            tare: [Tare {
                electrodes: electrode_rest,
                pressure: pressure_rest,
            }; NUM_FINGERS],
            input: [0.0; ELECTRODE_COUNT],
        }
    }

    fn check(&self, electrodes: &[f64], pressure: f64) -> Result<(), Rejection> {
        if electrodes.len() != ELECTRODE_COUNT {
            return Err(Rejection::WrongSize(electrodes.len()));
        }
        let (lo, hi) = self.config.electrode_range;
        for (i, &v) in electrodes.iter().enumerate() {
            if !v.is_finite() {
                return Err(Rejection::NonFinite { electrode: Some(i) });
            }
            if v < lo || v > hi {
                return Err(Rejection::OutOfRange {
                    electrode: i,
                    value: v,
                });
            }
        }
        if !pressure.is_finite() {
            return Err(Rejection::NonFinite { electrode: None });
        }
        Ok(())
    }

    /// One raw frame of `finger` with that finger's joints `q` (rad).
    pub fn step(
        &mut self,
        finger: Finger,
        electrodes: &[f64],
        pressure: f64,
        q: &SVector<f64, 4>,
    ) -> Result<ContactEstimate, Rejection> {
        self.check(electrodes, pressure)?;
        let tare = &mut self.tare[finger.index()];
        let (Some(rest_e), Some(rest_p)) = (tare.electrodes.as_mut(), tare.pressure.as_mut())
        else {
            let mut e = [0.0; ELECTRODE_COUNT];
            e.copy_from_slice(electrodes);
            tare.electrodes.get_or_insert(e);
            tare.pressure.get_or_insert(pressure);
            return Ok(ContactEstimate::NoContact);
        };
        let rise = pressure - *rest_p;
        if rise <= self.config.contact_threshold {
            let a = self.config.tare_rate;
            for (r, v) in rest_e.iter_mut().zip(electrodes) {
                *r += a * (v - *r);
            }
            *rest_p += a * (pressure - *rest_p);
            return Ok(ContactEstimate::NoContact);
        }
        for ((x, v), r) in self.input.iter_mut().zip(electrodes).zip(rest_e.iter()) {
            *x = (v - r) as f32;
        }
        let n = self
            .model
            .predict(&self.input)
            .map_err(|e| Rejection::Model(e.to_string()))?;
        let normal_b = Unit::try_new(Vector3::new(n[0] as f64, n[1] as f64, n[2] as f64), 1e-9)
            .ok_or_else(|| Rejection::Model("zero normal".into()))?;
        let pose = self.hand.fingertip_pose(finger, q);
        let capsule = self.hand.fingertip_capsule(finger);
        Ok(ContactEstimate::InContact {
            frame: contact_frame_in_palm(&pose, &capsule, &normal_b),
            normal_fingertip: normal_b,
            pressure_rise: rise,
        })
    }
}
