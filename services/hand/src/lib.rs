//! handsync-hand: the Allegro V4 left hand's kinematic model, read from the project's own MJCF
//! (`models/hand/allegro_left.xml`), and a SYNTHETIC BioTac forward model.
//!
//! Light on purpose (nalgebra + roxmltree, no MuJoCo, no bus): the real-robot controller links it.
//! Fingertip forward kinematics and translational Jacobians are fixed-size and allocation-free;
//! everything is expressed in the PALM body frame (the hand frame {N} of the paper, Eq. 28).

#![warn(missing_docs)]

mod chain;
mod error;
mod finger;
mod mjcf;
mod model;

pub mod biotac;

pub use chain::{FingerChain, JointAxis};
pub use error::HandError;
pub use finger::Finger;
pub use model::{
    ALLEGRO_LEFT_MJCF, FingertipCapsule, HandModel, JOINTS_PER_FINGER, NUM_FINGERS, NUM_JOINTS,
};
