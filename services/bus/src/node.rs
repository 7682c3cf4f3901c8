//! A service instance on the bus: its session, liveliness token, counters and health.
//!
//! Lifecycle: [`Node::start`] opens the session, declares `handsync/<hand>/alive/<service>/<instance>`
//! and starts publishing [`Health`] on `handsync/<hand>/health/<service>/<instance>` every
//! [`NodeOptions::health_period`]; [`Node::stop`] publishes a last "stopping" health, removes the
//! token and closes the session.

use crate::config::BusConfig;
use crate::error::{BusError, BusResult};
use crate::keys::Keys;
use crate::message::BusMessage;
use crate::metrics::{MetricsRegistry, MetricsServer, MetricsSource, serve_metrics};
use crate::publisher::{Qos, TypedPublisher, wall_clock_ns};
use crate::service_state::ServiceState;
use crate::slot::SlotReader;
use crate::stats::StatsRegistry;
use crate::subscriber::{TypedSubscriber, latest_value_handler};
use handsync_proto::v1::{Clock, Header, Health};
use prost::Message;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Options of a node.
#[derive(Debug, Clone)]
pub struct NodeOptions {
    /// How often health is published.
    pub health_period: Duration,
}

impl Default for NodeOptions {
    fn default() -> Self {
        Self {
            health_period: Duration::from_secs(1),
        }
    }
}

#[derive(Debug, Clone)]
struct HealthState {
    state: ServiceState,
    detail: String,
}

/// One running service instance.
pub struct Node {
    session: zenoh::Session,
    keys: Keys,
    service: String,
    instance: String,
    stats: StatsRegistry,
    metrics: MetricsRegistry,
    state: Arc<Mutex<HealthState>>,
    token: Option<zenoh::liveliness::LivelinessToken>,
    health_task: Option<tokio::task::JoinHandle<()>>,
    health_key: String,
    started: Instant,
}

impl Node {
    /// Opens a session with `config` and announces `service`/`instance`.
    pub async fn start(config: &BusConfig, service: &str, instance: &str) -> BusResult<Node> {
        let session = zenoh::open(config.to_zenoh()?)
            .await
            .map_err(BusError::zenoh)?;
        Self::with_session(
            session,
            &config.hand,
            service,
            instance,
            NodeOptions::default(),
        )
        .await
    }

    /// Announces `service`/`instance` on an already open session (tests, embedding).
    pub async fn with_session(
        session: zenoh::Session,
        hand: &str,
        service: &str,
        instance: &str,
        options: NodeOptions,
    ) -> BusResult<Node> {
        let keys = Keys::new(hand)?;
        let alive = keys.alive(service, instance)?;
        let health_key = keys.health(service, instance)?;
        let token = session
            .liveliness()
            .declare_token(alive)
            .await
            .map_err(BusError::zenoh)?;
        let mut node = Node {
            session,
            keys,
            service: service.to_string(),
            instance: instance.to_string(),
            stats: StatsRegistry::default(),
            metrics: MetricsRegistry::default(),
            state: Arc::new(Mutex::new(HealthState {
                state: ServiceState::Running,
                detail: String::new(),
            })),
            token: Some(token),
            health_task: None,
            health_key,
            started: Instant::now(),
        };
        node.spawn_health(options.health_period).await?;
        Ok(node)
    }

    async fn spawn_health(&mut self, period: Duration) -> BusResult<()> {
        let publisher = self
            .session
            .declare_publisher(self.health_key.clone())
            .await
            .map_err(BusError::zenoh)?;
        let stats = self.stats.clone();
        let state = self.state.clone();
        let (service, instance, started) =
            (self.service.clone(), self.instance.clone(), self.started);
        let source = format!("{service}/{instance}");
        self.health_task = Some(tokio::spawn(async move {
            let mut tick = tokio::time::interval(period);
            let mut seq = 0;
            loop {
                tick.tick().await;
                seq += 1;
                let msg =
                    health_message(&service, &instance, &source, seq, started, &stats, &state);
                if let Err(e) = publisher.put(msg.encode_to_vec()).await {
                    tracing::debug!("health publish failed: {e}");
                }
            }
        }));
        Ok(())
    }

    /// The zenoh session (for queryables, liveliness queries and other plain zenoh use).
    pub fn session(&self) -> &zenoh::Session {
        &self.session
    }
    /// The keys of the hand this node serves.
    pub fn keys(&self) -> &Keys {
        &self.keys
    }
    /// `<service>/<instance>`, the `source` of this node's headers.
    pub fn source(&self) -> String {
        format!("{}/{}", self.service, self.instance)
    }
    /// Counters of every key this node publishes or subscribes.
    pub fn stats(&self) -> &StatsRegistry {
        &self.stats
    }

    /// The service's own Prometheus counters and gauges (rendered beside the key counters).
    pub fn metrics(&self) -> &MetricsRegistry {
        &self.metrics
    }

    /// What this node's metrics endpoint renders.
    pub fn metrics_source(&self) -> MetricsSource {
        MetricsSource {
            service: self.service.clone(),
            instance: self.instance.clone(),
            started: self.started,
            stats: self.stats.clone(),
            metrics: self.metrics.clone(),
        }
    }

    /// Serves this node's counters in Prometheus text format on `addr` (`GET /metrics`).
    pub async fn serve_metrics(&self, addr: std::net::SocketAddr) -> BusResult<MetricsServer> {
        serve_metrics(addr, self.metrics_source()).await
    }

    /// Sets the state and detail reported in health.
    pub fn set_state(&self, state: ServiceState, detail: &str) {
        if let Ok(mut s) = self.state.lock() {
            s.state = state;
            detail.clone_into(&mut s.detail);
        }
    }

    /// A publisher of `M` on `key`.
    pub async fn publisher<M: BusMessage>(
        &self,
        key: &str,
        qos: Qos,
    ) -> BusResult<TypedPublisher<M>> {
        TypedPublisher::declare(
            &self.session,
            key,
            &self.source(),
            qos,
            self.stats.register(key),
        )
        .await
    }

    /// Calls `handler` with every accepted `M` on `key` (from a zenoh thread: keep it short).
    pub async fn subscribe<M, F>(&self, key: &str, handler: F) -> BusResult<TypedSubscriber>
    where
        M: BusMessage,
        F: Fn(M, &str) + Send + Sync + 'static,
    {
        TypedSubscriber::declare::<M, F>(&self.session, key, self.stats.register(key), handler)
            .await
    }

    /// Hands the latest accepted `M` on `key`, converted to plain data `T`, to a real-time
    /// reader through a wait-free slot. `convert` returning `None` drops the message.
    pub async fn subscribe_latest<M, T>(
        &self,
        key: &str,
        initial: T,
        convert: impl Fn(&M) -> Option<T> + Send + Sync + 'static,
    ) -> BusResult<(TypedSubscriber, SlotReader<T>)>
    where
        M: BusMessage,
        T: Copy + Send + 'static,
    {
        let (handler, reader) = latest_value_handler(initial, convert);
        Ok((self.subscribe::<M, _>(key, handler).await?, reader))
    }

    /// Queues accepted `M`s on `key` into a bounded channel (oldest kept, newest dropped when
    /// full, counted as a warning).
    pub async fn subscribe_channel<M: BusMessage>(
        &self,
        key: &str,
        capacity: usize,
    ) -> BusResult<(TypedSubscriber, tokio::sync::mpsc::Receiver<(String, M)>)> {
        let (tx, rx) = tokio::sync::mpsc::channel(capacity.max(1));
        let sub = self
            .subscribe::<M, _>(key, move |m, k| {
                if tx.try_send((k.to_string(), m)).is_err() {
                    tracing::debug!(
                        key = k,
                        "subscriber channel full or closed: message dropped"
                    );
                }
            })
            .await?;
        Ok((sub, rx))
    }

    /// Publishes a last health ("stopping"), withdraws the liveliness token, closes the session.
    pub async fn stop(mut self) -> BusResult<()> {
        if let Some(t) = self.health_task.take() {
            t.abort();
        }
        if let Ok(mut s) = self.state.lock() {
            s.state = ServiceState::Stopping; // the detail (counters a service keeps there) stays
        }
        let msg = health_message(
            &self.service,
            &self.instance,
            &self.source(),
            u64::MAX,
            self.started,
            &self.stats,
            &self.state,
        );
        let _ = self
            .session
            .put(self.health_key.clone(), msg.encode_to_vec())
            .await;
        if let Some(t) = self.token.take() {
            t.undeclare().await.map_err(BusError::zenoh)?;
        }
        self.session.close().await.map_err(BusError::zenoh)
    }
}

impl Drop for Node {
    fn drop(&mut self) {
        if let Some(t) = self.health_task.take() {
            t.abort();
        }
    }
}

fn health_message(
    service: &str,
    instance: &str,
    source: &str,
    sequence: u64,
    started: Instant,
    stats: &StatsRegistry,
    state: &Mutex<HealthState>,
) -> Health {
    // A poisoned lock (a thread panicked while setting it): "unknown", no ServiceState.
    let (state, detail) = state.lock().map_or_else(
        |_| ("unknown".to_string(), String::new()),
        |s| (s.state.as_str().to_string(), s.detail.clone()),
    );
    Health {
        header: Some(Header {
            stamp_ns: wall_clock_ns(),
            sequence,
            source: source.to_string(),
            clock: Clock::Wall as i32,
        }),
        service: service.to_string(),
        instance: instance.to_string(),
        uptime_ms: started.elapsed().as_millis() as u64,
        counters: stats.snapshot(),
        state,
        detail,
    }
}

/// Service instances currently alive on the bus for `keys`' hand: `(service, instance)` pairs.
pub async fn alive_services(
    session: &zenoh::Session,
    keys: &Keys,
    timeout: Duration,
) -> BusResult<Vec<(String, String)>> {
    let replies = session
        .liveliness()
        .get(keys.alive_all())
        .timeout(timeout)
        .await
        .map_err(BusError::zenoh)?;
    let mut out = Vec::new();
    while let Ok(reply) = replies.recv_async().await {
        if let Ok(sample) = reply.result() {
            let parts: Vec<&str> = sample.key_expr().as_str().rsplitn(3, '/').collect();
            if parts.len() == 3 {
                out.push((parts[1].to_string(), parts[0].to_string()));
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Decodes a `Health` payload (for dashboards and tests).
pub fn decode_health(bytes: &[u8]) -> BusResult<Health> {
    crate::subscriber::decode::<Health>(bytes)
}
