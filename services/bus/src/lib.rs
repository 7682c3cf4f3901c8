//! handsync's bus: everything between services goes over zenoh through this crate.
//!
//! - [`BusConfig`]: session configuration, embedded default (peer, loopback, no multicast)
//!   layered with a file, the environment and the command line.
//! - [`Keys`]: every key expression (`handsync/<hand>/<area>/<item>`) and
//!   [`message_type_of`] to map a key back to its protobuf type.
//! - [`Node`]: one service instance: liveliness token, periodic [`Health`](handsync_proto::v1::Health)
//!   with per-key counters, typed publishers and subscribers.
//! - [`TypedSubscriber`]: a payload that fails to decode or validate is counted, logged once per
//!   burst and dropped; never a panic.
//! - [`latest_slot`]: the wait-free latest-value hand-over to a real-time loop.
//! - [`metrics`]: the node's counters and a service's own gauges in Prometheus text format.
//! - [`testing`]: isolated loopback sessions for tests, every wait bounded.

#[cfg(feature = "cli")]
pub mod cli;
mod config;
mod error;
mod keys;
mod latency;
mod message;
pub mod metrics;
mod node;
mod publisher;
mod slot;
mod stats;
mod subscriber;
pub mod testing;

pub use config::{
    BusConfig, BusLayer, DEFAULT_HAND, DEFAULT_LISTEN, DEFAULT_MAX_MESSAGE_SIZE,
    DEFAULT_RENDEZVOUS, MIN_MAX_MESSAGE_SIZE, Mode,
};
pub use error::{BusError, BusResult};
pub use keys::{
    FINGERS, Keys, ROOT, check_part, finger_chunk, is_command_key, message_type_of, parse_finger,
    segmenter,
};
pub use latency::Percentiles;
pub use message::BusMessage;
pub use node::{Node, NodeOptions, alive_services, decode_health};
pub use publisher::{Qos, TypedPublisher, wall_clock_ns};
pub use slot::{SlotReader, SlotWriter, latest_slot};
pub use stats::{KeyStats, StatsRegistry};
pub use subscriber::{TypedSubscriber, decode, latest_value_handler};

/// Re-exported so services depend on one zenoh version through this crate.
pub use zenoh;
