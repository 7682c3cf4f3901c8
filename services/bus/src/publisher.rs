//! Typed publishers: stamp the header (sequence, time, source), encode, put.

use crate::error::{BusError, BusResult};
use crate::message::BusMessage;
use crate::stats::KeyStats;
use handsync_proto::v1::Clock;
use std::marker::PhantomData;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use zenoh::qos::{CongestionControl, Priority};

/// How a stream is delivered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Qos {
    /// Control traffic (joint state, torque commands): real-time priority, sent at once
    /// (express), dropped rather than queued under congestion: only the latest value matters.
    Control,
    /// Sensor and telemetry streams: data priority, dropped under congestion.
    Stream,
    /// Plans, results, health: delivered reliably, blocking under congestion.
    Reliable,
}

/// Nanoseconds since the Unix epoch.
pub fn wall_clock_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// Publishes messages of type `M` on one key.
pub struct TypedPublisher<M: BusMessage> {
    publisher: zenoh::pubsub::Publisher<'static>,
    sequence: AtomicU64,
    source: String,
    stats: Arc<KeyStats>,
    _m: PhantomData<fn(M)>,
}

impl<M: BusMessage> TypedPublisher<M> {
    pub(crate) async fn declare(
        session: &zenoh::Session,
        key: &str,
        source: &str,
        qos: Qos,
        stats: Arc<KeyStats>,
    ) -> BusResult<Self> {
        let (priority, congestion, express) = match qos {
            Qos::Control => (Priority::RealTime, CongestionControl::Drop, true),
            Qos::Stream => (Priority::Data, CongestionControl::Drop, false),
            Qos::Reliable => (Priority::Data, CongestionControl::Block, false),
        };
        let publisher = session
            .declare_publisher(key.to_string())
            .priority(priority)
            .congestion_control(congestion)
            .express(express)
            .await
            .map_err(BusError::zenoh)?;
        Ok(Self {
            publisher,
            sequence: AtomicU64::new(0),
            source: source.to_string(),
            stats,
            _m: PhantomData,
        })
    }

    /// Stamps `msg` (next sequence number; wall-clock stamp unless one is set; source) and
    /// publishes it. Returns the sequence number used.
    pub async fn put(&self, mut msg: M) -> BusResult<u64> {
        let seq = self.stamp(&mut msg);
        self.put_raw(msg.encode_to_vec()).await?;
        Ok(seq)
    }

    /// [`TypedPublisher::put`] without an async runtime: for a plain thread or a zenoh
    /// callback, where `block_on` is not allowed (the controller's command paths).
    pub fn put_wait(&self, mut msg: M) -> BusResult<u64> {
        use zenoh::Wait;
        let seq = self.stamp(&mut msg);
        self.publisher
            .put(msg.encode_to_vec())
            .wait()
            .map_err(BusError::zenoh)?;
        self.stats.on_published();
        Ok(seq)
    }

    /// Stamps the header of `msg` as [`TypedPublisher::put`] would, without sending it.
    pub fn stamp(&self, msg: &mut M) -> u64 {
        let seq = self.sequence.fetch_add(1, Ordering::Relaxed) + 1;
        let h = msg.header_mut();
        h.sequence = seq;
        if h.stamp_ns == 0 {
            h.stamp_ns = wall_clock_ns();
            h.clock = Clock::Wall as i32;
        }
        if h.source.is_empty() {
            h.source.clone_from(&self.source);
        }
        seq
    }

    /// Publishes already-encoded bytes (replay, tests of bad input).
    pub async fn put_raw(&self, bytes: Vec<u8>) -> BusResult<()> {
        self.publisher.put(bytes).await.map_err(BusError::zenoh)?;
        self.stats.on_published();
        Ok(())
    }

    /// True when at least one subscriber matches this key (used to wait for discovery).
    pub async fn has_subscribers(&self) -> bool {
        self.publisher
            .matching_status()
            .await
            .map(|m| m.matching())
            .unwrap_or(false)
    }

    /// The key published on.
    pub fn key(&self) -> &str {
        self.publisher.key_expr().as_str()
    }

    /// Counters of this key.
    pub fn stats(&self) -> &KeyStats {
        &self.stats
    }
}
