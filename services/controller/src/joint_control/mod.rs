//! Section V: joint-space control of one finger.

pub mod adaptive_law;
pub mod gains_file;
pub mod impedance_regulation;
pub mod lyapunov;
pub mod passive_ds;
pub mod reference_model;
