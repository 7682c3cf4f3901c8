//! A SYNTHETIC BioTac forward model: contact (location, normal direction, force) on the
//! fingertip → 19 electrode impedances ρ ∈ ℝ¹⁹ and a fluid pressure value.
//!
//! THIS IS NOT A MODEL OF A REAL SENSOR'S CALIBRATION. There is no BioTac here; the plant
//! (services/sim) publishes these frames so that the tactile pipeline (Appendix C, Eq. 28:
//! n̂ = Rᵀ f_NN(ρ)) has data whose electrode pattern depends smoothly and learnably on where,
//! in which direction and how hard the fingertip is pressed, and the tactile service's data
//! generator reuses the same model. Its structure:
//!
//! * electrodes placed on the fingertip capsule's palmar half in a 19-site pattern that
//!   approximates the BioTac's published layout (rows along the pad, a ring around the tip and
//!   one at the apex) — see [`ElectrodeLayout`];
//! * each electrode's impedance rises with the normal (compressive) force, weighted by a
//!   Gaussian of its distance to the contact point and by how much it faces the contact
//!   normal, plus a signed shear term (fluid pushed towards the electrodes downstream of the
//!   tangential force); a tanh saturation keeps readings bounded;
//! * the pressure channel rises with the normal force and saturates;
//! * seeded Gaussian noise (ChaCha8), so runs are reproducible.
//!
//! Every coefficient is in [`BiotacParams`]; the values are our choices, in raw-count units of
//! the same order as a BioTac's 12-bit readings.

mod layout;
mod sensor;

pub use layout::{ELECTRODE_COUNT, Electrode, ElectrodeLayout};
pub use sensor::{BiotacContact, BiotacError, BiotacModel, BiotacParams, BiotacReading};
