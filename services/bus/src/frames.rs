//! The names of the coordinate frames handsync's transforms use. One set for every bridge
//! (`handsync-foxglove`'s `/tf`, `handsync-ros2`'s `/tf`), so a user sees one tree whichever
//! viewer draws it. Every handsync vector is in the palm frame unless its message names
//! another.

use crate::keys::finger_chunk;
use handsync_proto::v1::Finger;

/// The root frame: the palm.
pub const PALM_FRAME: &str = "palm";
/// The object's frame.
pub const OBJECT_FRAME: &str = "object";

/// `fingertip_<finger>`: `fingertip_index`, …, `fingertip_thumb`.
pub fn fingertip_frame(finger: Finger) -> String {
    format!("fingertip_{}", finger_chunk(finger))
}

/// `contact_<finger>`: where that finger's contact is.
pub fn contact_frame(finger: Finger) -> String {
    format!("contact_{}", finger_chunk(finger))
}

/// `frame`, or the palm when it is empty (a message that names no frame is in the palm's).
pub fn frame_or_palm(frame: &str) -> &str {
    if frame.is_empty() { PALM_FRAME } else { frame }
}
