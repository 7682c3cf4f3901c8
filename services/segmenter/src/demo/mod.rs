//! Demonstrations: file format, loading, observation ψ, synthetic finger gaiting.

pub(crate) mod format;
pub(crate) mod observation;
pub(crate) mod synthetic;
