//! The service's real-time side, with no bus: the wait-free slot ends the loop reads and
//! writes ([`SlotIo`]), the thread that releases cycles ([`RtThread`]: on each new joint state
//! or at a fixed rate), the hand-off-free variant that runs the cycle in the thread delivering
//! the joint state ([`CallbackLoop`]), the loop's clock and its thread set-up. The binary only
//! wires these to zenoh; the tests run this code, not a copy of it.

mod callback;
mod clock;
mod exclusive;
mod rt_thread;
mod slot_io;
mod thread_setup;

pub use callback::CallbackLoop;
pub use clock::{instant_ns, now_ns, sleep_until};
pub use exclusive::TryExclusive;
pub use rt_thread::RtThread;
pub use slot_io::{BusEnds, SlotIo, loop_slots};
pub use thread_setup::{ThreadSetup, configure_current_thread};
