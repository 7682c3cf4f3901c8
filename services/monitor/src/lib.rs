//! handsync's monitor: the bus decoded into compact JSON frames for a browser dashboard.
//!
//! - [`Aggregator`]: typed bus messages in, one [`Frame`] per browser tick out (default 20 Hz):
//!   per-finger tracking error, α_i and z^c (Eq. 7, Eq. 10), torques, κ against κ* (Eq. 14), grasp
//!   η and λ (Eq. 15), contact normals, object pose error against the task goal, service health
//!   from liveliness tokens and health messages, loop jitter and deadline misses, segmentation
//!   job progress. The controller's ≥ 100 Hz telemetry is reduced per tick (latest value plus
//!   the window's maxima), so no spike is lost to downsampling.
//! - [`web`]: the axum app: the page (HTML + JS + canvas, embedded), the WebSocket stream, and
//!   the only two commands (task goal, sim disturbance), behind the operator token ([`auth`]).
//!
//! No bus here: the `handsync-monitor` binary subscribes over zenoh and feeds the aggregator,
//! so everything in this library is tested with plain messages. The keys and message checks
//! come from `handsync-bus` without its session (its `wire` feature); [`web`] (axum, tokio)
//! is part of the `service` feature.

#![warn(missing_docs)]

pub mod aggregate;
pub mod assets;
pub mod auth;
pub mod commands;
mod error;
pub mod frame;
pub mod geometry;
pub mod services;
pub mod telemetry;
#[cfg(feature = "service")]
pub mod web;

pub use aggregate::Aggregator;
pub use error::{MonitorError, MonitorResult};
pub use frame::Frame;
