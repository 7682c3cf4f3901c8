//! The handsync wire contract: every message on the bus, generated from `proto/handsync/v1`.
//!
//! Plain proto3 (package `handsync.v1`), so any protobuf toolchain can use the same files; the
//! Python example in `examples/python/` generates its code from them with `grpcio-tools`.
//!
//! The conversions to and from the libraries' types live here too, once (`From` impls and
//! checked accessors such as [`v1::Vec3::finite`], [`v1::Finger::named`]; nalgebra and the hand
//! model's finger with the `model` feature).

#![warn(missing_docs)]

#[allow(clippy::all, missing_docs)]
pub mod v1 {
    include!(concat!(env!("OUT_DIR"), "/handsync.v1.rs"));
}

/// The serialized `FileDescriptorSet` of every handsync message (the schema recordings carry).
pub const FILE_DESCRIPTOR_SET: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/handsync_descriptor.bin"));

/// Number of joints of the Allegro hand (4 fingers × 4 joints).
pub const NUM_JOINTS: usize = 16;
/// Number of fingers.
pub const NUM_FINGERS: usize = 4;
/// BioTac electrodes per fingertip.
pub const NUM_ELECTRODES: usize = 19;

mod wire;

pub use v1::*;
