//! handsync's bus: everything between services goes over zenoh through this crate.
//!
//! - [`BusConfig`]: session configuration, embedded default (peer, loopback, no multicast)
//!   layered with a file, the environment and the command line.
//! - [`Keys`]: every key expression (`handsync/<hand>/<area>/<item>`) and
//!   [`message_type_of`] to map a key back to its protobuf type.
//! - [`Node`]: one service instance: liveliness token, periodic [`Health`](handsync_proto::v1::Health)
//!   with per-key counters and a [`ServiceState`], typed publishers and subscribers.
//! - [`TypedSubscriber`]: a payload that fails to decode or validate is counted, logged once per
//!   burst and dropped; never a panic.
//! - [`latest_slot`]: the wait-free latest-value hand-over to a real-time loop.
//! - [`metrics`]: the node's counters and a service's own gauges in Prometheus text format.
//! - [`sigterm`]: the clean stop of a child service process.
//! - [`testing`]: isolated loopback sessions for tests, every wait bounded, and
//!   [`testing::ServiceProcess`], a service binary under test on such a bus.
//!
//! Without the default `session` feature only [`latest_slot`] and [`Percentiles`] remain: no
//! zenoh, tokio or prost, so a library's real-time code can use the hand-over with no bus. The
//! `wire` feature adds back the keys and the payload contract ([`BusMessage`]), still without
//! zenoh or tokio.

#![warn(missing_docs)]

#[cfg(feature = "cli")]
pub mod cli;
#[cfg(feature = "session")]
mod config;
#[cfg(feature = "wire")]
mod error;
#[cfg(feature = "wire")]
mod frames;
#[cfg(feature = "wire")]
mod keys;
mod latency;
#[cfg(feature = "wire")]
mod message;
#[cfg(feature = "session")]
pub mod metrics;
#[cfg(feature = "session")]
mod node;
#[cfg(feature = "session")]
mod process;
#[cfg(feature = "session")]
mod publisher;
#[cfg(feature = "wire")]
mod service_state;
mod slot;
#[cfg(feature = "session")]
mod stats;
#[cfg(feature = "session")]
mod subscriber;
#[cfg(feature = "session")]
pub mod testing;

pub use latency::Percentiles;
pub use slot::{SlotReader, SlotWriter, latest_slot};

#[cfg(feature = "wire")]
pub use wire::*;

/// What the `wire` feature adds.
#[cfg(feature = "wire")]
mod wire {
    pub use crate::error::{BusError, BusResult};
    pub use crate::frames::{
        OBJECT_FRAME, PALM_FRAME, contact_frame, fingertip_frame, frame_or_palm,
    };
    pub use crate::keys::{
        FINGERS, Keys, ROOT, check_part, finger_chunk, is_command_key, message_type_of,
        parse_finger, segmenter,
    };
    pub use crate::message::BusMessage;
    pub use crate::service_state::ServiceState;
}

#[cfg(feature = "session")]
pub use session::*;

/// What the `session` feature adds.
#[cfg(feature = "session")]
mod session {
    pub use crate::config::{
        BusConfig, BusLayer, DEFAULT_HAND, DEFAULT_LISTEN, DEFAULT_MAX_MESSAGE_SIZE,
        DEFAULT_RENDEZVOUS, MIN_MAX_MESSAGE_SIZE, Mode,
    };
    pub use crate::node::{Node, NodeOptions, alive_services, decode_health};
    pub use crate::process::{sigterm, sigterm_pid};
    pub use crate::publisher::{Qos, TypedPublisher, wall_clock_ns};
    pub use crate::stats::{KeyStats, StatsRegistry};
    pub use crate::subscriber::{TypedSubscriber, decode, latest_value_handler};

    /// Re-exported so services depend on one zenoh version through this crate.
    pub use zenoh;
}
