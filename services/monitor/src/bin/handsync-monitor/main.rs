//! `handsync-monitor`: the web dashboard. Subscribes over zenoh (embedded default, or
//! `--connect` a remote router: it runs on an operator's laptop), folds the bus into frames
//! ([`handsync_monitor::Aggregator`]) at `--rate-hz`, and serves the page and the WebSocket on
//! `--http`. Read-only unless an operator token is configured. See services/monitor/README.md.

mod bus;
mod ticker;

use anyhow::Context;
use clap::Parser;
use handsync_bus::Node;
use handsync_bus::cli::{BusArgs, MetricsArgs, init_logging, shutdown_signal};
use handsync_monitor::Aggregator;
use handsync_monitor::auth::OperatorAuth;
use handsync_monitor::frame::Hello;
use handsync_monitor::web::{self, AppState, WebMetrics};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

#[derive(Debug, Parser)]
#[command(
    name = "handsync-monitor",
    about = "Web dashboard of a handsync bus (HTML + WebSocket)"
)]
struct Cli {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    metrics: MetricsArgs,
    /// Address the dashboard listens on (also HANDSYNC_MONITOR_HTTP). Bind 0.0.0.0 only on a
    /// trusted network: the page is readable by anyone who reaches it.
    #[arg(long, env = "HANDSYNC_MONITOR_HTTP", default_value = "127.0.0.1:8080")]
    http: SocketAddr,
    /// Frames per second sent to browsers (1–60).
    #[arg(long, default_value_t = 20.0)]
    rate_hz: f64,
    /// Instance name on the bus (default: mon-<pid>, so several dashboards can watch at once).
    #[arg(long)]
    instance: Option<String>,
    /// File whose first line is the operator token that enables commands (task goals, sim
    /// disturbances). HANDSYNC_MONITOR_TOKEN sets it too; without either the monitor is
    /// read-only.
    #[arg(long)]
    operator_token_file: Option<PathBuf>,
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> anyhow::Result<()> {
    init_logging();
    // Installed first: a SIGTERM during start-up still gets the clean stop.
    let shutdown = shutdown_signal();
    let cli = Cli::parse();
    if !(1.0..=60.0).contains(&cli.rate_hz) {
        anyhow::bail!("--rate-hz {} is outside [1, 60]", cli.rate_hz);
    }
    let env_token = std::env::var("HANDSYNC_MONITOR_TOKEN").ok();
    let auth = OperatorAuth::load(cli.operator_token_file.as_deref(), env_token.as_deref())?;
    let config = cli.bus.resolve()?;
    let instance = cli
        .instance
        .clone()
        .unwrap_or_else(|| format!("mon-{}", std::process::id()));
    let listener = tokio::net::TcpListener::bind(cli.http)
        .await
        .with_context(|| {
            format!(
                "the dashboard cannot listen on {} (in use? pick another with --http)",
                cli.http
            )
        })?;
    let http = listener.local_addr()?;

    let node = Node::start(&config, "monitor", &instance).await?;
    let _metrics = cli.metrics.serve(&node).await?;
    let started = Instant::now();
    let agg = Arc::new(Mutex::new(Aggregator::new(started)));
    let subs = bus::subscribe(&node, &agg).await?;
    let (commands_tx, commands_rx) = tokio::sync::mpsc::channel(16);
    let publish = tokio::spawn(bus::publish_commands(
        node.publisher(&node.keys().task_goal(), handsync_bus::Qos::Reliable)
            .await?,
        node.publisher(&node.keys().sim_disturbance(), handsync_bus::Qos::Reliable)
            .await?,
        commands_rx,
    ));

    let hello = Hello {
        kind: "hello",
        hand: config.hand.clone(),
        rate_hz: cli.rate_hz,
        commands: auth.enabled(),
        fingers: ["ff", "mf", "rf", "th"],
    };
    let (frames_tx, frames_rx) = tokio::sync::watch::channel(Arc::<str>::from("{}"));
    let ticker = tokio::spawn(ticker::run(
        agg.clone(),
        node.stats().clone(),
        ticker::TickerMetrics::new(node.metrics())?,
        frames_tx,
        Duration::from_secs_f64(1.0 / cli.rate_hz),
    ));
    let state = AppState::new(
        frames_rx,
        Arc::from(serde_json::to_string(&hello)?),
        auth.clone(),
        commands_tx,
        WebMetrics::new(node.metrics())?,
    );
    println!("handsync monitor: dashboard at http://{http}/");
    println!(
        "handsync monitor: hand {}, {} Hz, {}",
        config.hand,
        cli.rate_hz,
        if auth.enabled() {
            "operator commands enabled (token required)"
        } else {
            "read-only"
        }
    );
    let server = axum::serve(listener, web::router(state)).with_graceful_shutdown(shutdown);
    let result = server.await.context("serving the dashboard");
    ticker.abort();
    publish.abort();
    drop(subs);
    node.stop().await?;
    result
}
