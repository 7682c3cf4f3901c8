//! The sticky HDP-HMM (Fox et al. 2011) and its autoregressive variant, the sticky
//! HDP-AR-HMM: settings, sampler, trials and the protocol.

pub(crate) mod fastexp;
pub(crate) mod kernel;
pub(crate) mod known_hmm;
pub(crate) mod linalg;
pub(crate) mod mniw;
pub(crate) mod niw;
pub(crate) mod observations;
pub(crate) mod protocol;
pub(crate) mod sampler;
pub(crate) mod settings;
pub(crate) mod special;
pub(crate) mod sticky;
pub(crate) mod trial;
