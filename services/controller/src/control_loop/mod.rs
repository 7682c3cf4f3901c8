//! The service's real-time cycle, with no bus: plain `Copy` inputs (what the wait-free slots
//! hold), one `cycle` per period or per new joint state, plain `Copy` outputs. The binary wires
//! the [`LoopIo`] to handsync-bus slots; tests wire it to anything.

pub mod approach;
pub mod cycle;
pub mod plan_feed;
pub mod samples;
pub mod timing;
