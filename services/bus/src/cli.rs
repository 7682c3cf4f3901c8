//! Command-line arguments every handsync binary shares, and graceful shutdown on signals.

use crate::config::{BusConfig, BusLayer, Mode};
use crate::error::BusResult;
use std::path::PathBuf;

/// Bus options of a handsync binary: the command-line layer over file and environment.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct BusArgs {
    /// handsync TOML config file (also HANDSYNC_CONFIG).
    #[arg(long, global = true)]
    pub config: Option<PathBuf>,
    /// Hand served: handsync/<hand>/... (also HANDSYNC_HAND; default "left").
    #[arg(long, global = true)]
    pub hand: Option<String>,
    /// zenoh mode: peer, client or router (also HANDSYNC_ZENOH_MODE; default peer).
    #[arg(long, global = true)]
    pub mode: Option<String>,
    /// Endpoint to connect to, repeatable, e.g. tcp/10.0.0.2:7447 (also HANDSYNC_ZENOH_CONNECT).
    #[arg(long, global = true)]
    pub connect: Vec<String>,
    /// Endpoint to listen on, repeatable (also HANDSYNC_ZENOH_LISTEN).
    #[arg(long, global = true)]
    pub listen: Vec<String>,
    /// A zenoh JSON5 config file as the base (TLS, auth, access control; also HANDSYNC_ZENOH_CONFIG).
    #[arg(long, global = true)]
    pub zenoh_config: Option<PathBuf>,
    /// Largest message accepted, bytes (also HANDSYNC_ZENOH_MAX_MESSAGE_SIZE; default 32 MiB).
    #[arg(long, global = true, value_name = "BYTES")]
    pub max_message_size: Option<usize>,
}

impl BusArgs {
    /// The command-line layer.
    pub fn layer(&self) -> BusResult<BusLayer> {
        Ok(BusLayer {
            hand: self.hand.clone(),
            mode: self.mode.as_deref().map(str::parse::<Mode>).transpose()?,
            connect: (!self.connect.is_empty()).then(|| self.connect.clone()),
            listen: (!self.listen.is_empty()).then(|| self.listen.clone()),
            multicast_scouting: None,
            zenoh_config: self.zenoh_config.clone(),
            max_message_size: self.max_message_size,
        })
    }

    /// Embedded default → file → environment → these arguments.
    pub fn resolve(&self) -> BusResult<BusConfig> {
        BusConfig::load(self.config.as_deref(), self.layer()?)
    }

    /// Arguments reproducing `layer` on a child's command line.
    pub fn to_child_args(layer: &BusLayer) -> Vec<String> {
        let mut out = Vec::new();
        if let Some(h) = &layer.hand {
            out.extend(["--hand".to_string(), h.clone()]);
        }
        if let Some(m) = layer.mode {
            let m = match m {
                Mode::Peer => "peer",
                Mode::Client => "client",
                Mode::Router => "router",
            };
            out.extend(["--mode".to_string(), m.to_string()]);
        }
        for c in layer.connect.iter().flatten() {
            out.extend(["--connect".to_string(), c.clone()]);
        }
        for l in layer.listen.iter().flatten() {
            out.extend(["--listen".to_string(), l.clone()]);
        }
        if let Some(z) = &layer.zenoh_config {
            out.extend(["--zenoh-config".to_string(), z.display().to_string()]);
        }
        out
    }
}

/// The Prometheus endpoint of a service binary.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct MetricsArgs {
    /// Serve counters in Prometheus text format on this address, e.g. 127.0.0.1:9100
    /// (also HANDSYNC_METRICS; default: off).
    #[arg(long = "metrics", env = "HANDSYNC_METRICS", value_name = "ADDR")]
    pub metrics: Option<std::net::SocketAddr>,
}

impl MetricsArgs {
    /// Starts `node`'s metrics endpoint when an address was given; keep the result alive.
    pub async fn serve(
        &self,
        node: &crate::Node,
    ) -> BusResult<Option<crate::metrics::MetricsServer>> {
        match self.metrics {
            Some(addr) => node.serve_metrics(addr).await.map(Some),
            None => Ok(None),
        }
    }
}

/// A future that resolves when the process receives SIGINT (Ctrl-C) or SIGTERM.
///
/// The handlers are installed when this function is called, not when the future is first
/// polled: call it at the top of `main` so that a signal arriving during start-up is not
/// handled by the default action (which kills the process without its clean stop). Needs a
/// tokio runtime.
pub fn shutdown_signal() -> impl std::future::Future<Output = ()> + Send + 'static {
    #[cfg(unix)]
    let handlers = {
        use tokio::signal::unix::{SignalKind, signal};
        (
            signal(SignalKind::interrupt()),
            signal(SignalKind::terminate()),
        )
    };
    async move {
        #[cfg(unix)]
        match handlers {
            (Ok(mut int), Ok(mut term)) => {
                tokio::select! {
                    _ = int.recv() => {},
                    _ = term.recv() => {},
                }
            }
            _ => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
        #[cfg(not(unix))]
        {
            let _ = tokio::signal::ctrl_c().await;
        }
    }
}

/// Logging to stderr, filtered by RUST_LOG (default: info, zenoh's own chatter at warn).
pub fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| {
        tracing_subscriber::EnvFilter::new("info,zenoh=warn,zenoh_transport=warn")
    });
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}
