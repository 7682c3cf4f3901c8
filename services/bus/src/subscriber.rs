//! Typed subscribers: decode, validate, count; bad payloads are dropped, never a panic.

use crate::error::{BusError, BusResult};
use crate::message::BusMessage;
use crate::slot::{SlotReader, latest_slot};
use crate::stats::KeyStats;
use std::sync::{Arc, Mutex};

/// Decodes and validates one payload as `M`.
pub fn decode<M: BusMessage>(bytes: &[u8]) -> BusResult<M> {
    let m = M::decode(bytes).map_err(|source| BusError::Decode {
        type_name: M::TYPE_NAME,
        source,
    })?;
    m.validate().map_err(|why| BusError::Invalid {
        type_name: M::TYPE_NAME,
        why,
    })?;
    Ok(m)
}

/// A live subscription; dropping it (or [`TypedSubscriber::undeclare`]) ends it.
pub struct TypedSubscriber {
    inner: zenoh::pubsub::Subscriber<()>,
    stats: Arc<KeyStats>,
}

impl TypedSubscriber {
    pub(crate) async fn declare<M, F>(
        session: &zenoh::Session,
        key: &str,
        stats: Arc<KeyStats>,
        handler: F,
    ) -> BusResult<Self>
    where
        M: BusMessage,
        F: Fn(M, &str) + Send + Sync + 'static,
    {
        let s = stats.clone();
        let inner = session
            .declare_subscriber(key.to_string())
            .callback(move |sample| {
                s.on_received();
                let bytes = sample.payload().to_bytes();
                match decode::<M>(&bytes) {
                    Ok(m) => handler(m, sample.key_expr().as_str()),
                    Err(e @ BusError::Decode { .. }) => s.on_decode_error(&e),
                    Err(e) => s.on_invalid(&e),
                }
            })
            .await
            .map_err(BusError::zenoh)?;
        Ok(Self { inner, stats })
    }

    /// Counters of this subscription.
    pub fn stats(&self) -> &KeyStats {
        &self.stats
    }

    /// Ends the subscription.
    pub async fn undeclare(self) -> BusResult<()> {
        self.inner.undeclare().await.map_err(BusError::zenoh)
    }
}

/// Builds the handler that converts each accepted message into a `T` and writes it into a
/// wait-free slot, returning the slot's reader for the real-time side. The writer is behind a
/// mutex shared only among bus threads.
pub fn latest_value_handler<M, T>(
    initial: T,
    convert: impl Fn(&M) -> Option<T> + Send + Sync + 'static,
) -> (impl Fn(M, &str) + Send + Sync + 'static, SlotReader<T>)
where
    M: BusMessage,
    T: Copy + Send + 'static,
{
    let (writer, reader) = latest_slot(initial);
    let writer = Mutex::new(writer);
    let handler = move |m: M, _key: &str| {
        if let Some(v) = convert(&m)
            && let Ok(mut w) = writer.lock()
        {
            w.write(v);
        }
    };
    (handler, reader)
}
