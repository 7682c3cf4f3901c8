//! handsync live in Foxglove: what the `handsync-foxglove` service serves over the Foxglove
//! WebSocket protocol, as pure functions from handsync's protobuf messages to Foxglove's.
//!
//! Two kinds of channels ([`channels`]):
//! - **pass-through**: handsync's own messages (joint state, controller telemetry, grasp plan,
//!   object state, contacts, tactile frames), byte-compatible protobuf with the compiled
//!   `FileDescriptorSet` as schema and the zenoh key as topic: the same topics and schemas an
//!   MCAP file from `handsync record` holds, so one layout serves both.
//! - **derived**: Foxglove's well-known schemas the 3-D panel renders: `/tf`
//!   ([`foxglove::messages::FrameTransforms`]: palm → object, palm → each fingertip, built in
//!   [`frames`]) and `/scene` ([`foxglove::messages::SceneUpdate`]: fingertip spheres, contact
//!   normals as arrows, the object, the plan's attractors, built in [`scene`]).
//!
//! [`mcap3d`] adds the derived channels to a recording from `handsync record`, so the layout's
//! 3-D panel works on a file as it does live.
//!
//! No zenoh, tokio or command line here: those are the binary's (feature `service`). A message
//! the mapping refuses (a NaN, a missing field, an unknown finger) is a [`MapError`]; the
//! service counts it and drops it.

#![warn(missing_docs)]

pub mod channels;
mod error;
pub mod frames;
pub mod mcap3d;
pub mod scene;
mod throttle;

pub use error::{MapError, MapResult};
pub use throttle::Throttle;

use handsync_proto::v1 as pb;

pub use handsync_bus::{OBJECT_FRAME, PALM_FRAME, fingertip_frame};

/// A header stamp (nanoseconds, wall or sim clock) as a Foxglove timestamp; `None` when the
/// header or its stamp is absent (Foxglove then uses the receive time).
pub fn stamp(header: Option<&pb::Header>) -> Option<foxglove::messages::Timestamp> {
    let ns = header?.stamp_ns;
    if ns == 0 {
        return None;
    }
    // u64 nanoseconds reach 2554 in seconds; a u32 second count ends in 2106.
    let sec = u32::try_from(ns / 1_000_000_000).ok()?;
    Some(foxglove::messages::Timestamp::new(
        sec,
        (ns % 1_000_000_000) as u32,
    ))
}

/// The finger a wire value names, or [`MapError::UnknownFinger`].
pub(crate) fn finger_of(value: i32, what: impl FnOnce() -> String) -> MapResult<pb::Finger> {
    match pb::Finger::named(value) {
        Some(f) if f != pb::Finger::Unspecified => Ok(f),
        _ => Err(MapError::UnknownFinger {
            what: what(),
            value,
        }),
    }
}

/// A present, finite vector, or the error naming `what`.
pub(crate) fn vec3(v: Option<&pb::Vec3>, what: impl Fn() -> String) -> MapResult<[f64; 3]> {
    let v = v.ok_or_else(|| MapError::Missing { what: what() })?;
    v.finite()
        .ok_or_else(|| MapError::NonFinite { what: what() })
}

/// `frame`, or the palm when it is empty.
pub(crate) fn frame_or_palm(frame: &str) -> String {
    handsync_bus::frame_or_palm(frame).to_string()
}
