//! Section IV: finger synchronisation with coupled dynamical systems.

pub mod attractor_pair;
pub mod coupled_ds;
pub mod coupling;
pub mod intermediate_ds;
pub mod sequence;
pub mod task_space_ds;
