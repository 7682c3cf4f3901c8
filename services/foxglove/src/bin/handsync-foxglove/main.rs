//! `handsync-foxglove`: handsync live in Foxglove. Subscribes over zenoh (embedded default, or
//! `--connect` a router), serves the Foxglove WebSocket protocol on `--ws-listen`: handsync's
//! messages passed through with their protobuf schema (topic = zenoh key, as `handsync
//! record` writes them), plus `/tf` and `/scene` for the 3-D panel
//! ([`handsync_foxglove`]). See services/foxglove/README.md.

mod bridge;

use anyhow::Context as _;
use clap::Parser;
use handsync_bus::Node;
use handsync_bus::cli::{BusArgs, MetricsArgs, init_logging, shutdown_signal};
use std::io::BufWriter;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

#[derive(Debug, Parser)]
#[command(
    name = "handsync-foxglove",
    about = "Serves a handsync bus to Foxglove (WebSocket protocol): handsync protobuf, frames and a 3-D scene"
)]
struct Cli {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    metrics: MetricsArgs,
    /// Address the Foxglove WebSocket server listens on (also HANDSYNC_FOXGLOVE_WS). Not
    /// `--listen`: that is the bus's (a zenoh endpoint). Bind 0.0.0.0 only on a trusted
    /// network: anyone who reaches it reads the bus.
    #[arg(long, env = "HANDSYNC_FOXGLOVE_WS", default_value = "127.0.0.1:8765")]
    ws_listen: SocketAddr,
    /// Most updates a second of each `/tf` and `/scene` stream (0.1–1000); the handsync
    /// channels pass through unthrottled.
    #[arg(long, default_value_t = 30.0)]
    scene_hz: f64,
    /// Instance name on the bus (default: fox-<pid>, so several can run at once).
    #[arg(long)]
    instance: Option<String>,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, clap::Subcommand)]
enum Command {
    /// Copies an MCAP file from `handsync record` with `/tf` and `/scene` added (no bus), so
    /// the layout's 3-D panel works on the file too.
    Mcap {
        /// The recording.
        input: PathBuf,
        /// The copy with the 3-D scene (must not exist).
        output: PathBuf,
    },
}

/// `handsync-foxglove mcap IN OUT`.
fn add_scene(input: &Path, output: &Path) -> anyhow::Result<()> {
    let bytes = std::fs::read(input).with_context(|| format!("reading {}", input.display()))?;
    let file = std::fs::File::create_new(output)
        .with_context(|| format!("creating {} (it must not exist)", output.display()))?;
    let (stats, out) = handsync_foxglove::mcap3d::add_scene(&bytes, BufWriter::new(file))
        .with_context(|| format!("converting {}", input.display()))?;
    let file = out
        .into_inner()
        .map_err(|e| anyhow::anyhow!("flushing {}: {}", output.display(), e.error()))?;
    file.sync_all()?;
    println!(
        "{}: {} messages copied, {} /tf and {} /scene added ({} undecodable, {} refused by the mapping)",
        output.display(),
        stats.copied,
        stats.tf,
        stats.scene,
        stats.undecodable,
        stats.refused
    );
    Ok(())
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> anyhow::Result<()> {
    init_logging();
    // Installed first: a SIGTERM during start-up still gets the clean stop.
    let shutdown = shutdown_signal();
    let cli = Cli::parse();
    if let Some(Command::Mcap { input, output }) = &cli.command {
        return add_scene(input, output);
    }
    if !(0.1..=1000.0).contains(&cli.scene_hz) {
        anyhow::bail!("--scene-hz {} is outside [0.1, 1000]", cli.scene_hz);
    }
    let config = cli.bus.resolve()?;
    let instance = cli
        .instance
        .clone()
        .unwrap_or_else(|| format!("fox-{}", std::process::id()));

    let ctx = foxglove::Context::new();
    let server = foxglove::WebSocketServer::new()
        .name(format!("handsync {}", config.hand))
        .bind(cli.ws_listen.ip().to_string(), cli.ws_listen.port())
        .context(&ctx)
        .start()
        .await
        .with_context(|| {
            format!(
                "the Foxglove server cannot listen on {} (in use? pick another with --ws-listen)",
                cli.ws_listen
            )
        })?;

    let node = Node::start(&config, "foxglove", &instance).await?;
    let _metrics = cli.metrics.serve(&node).await?;
    let bridge = bridge::Bridge::new(&ctx, &node, cli.scene_hz)?;
    let subs = bridge.subscribe(&node).await?;
    println!(
        "handsync foxglove: ws://{}:{}  (Foxglove → Open connection → Foxglove WebSocket)",
        cli.ws_listen.ip(),
        server.port()
    );
    println!(
        "handsync foxglove: hand {}, {} handsync channels + /tf + /scene (≤ {} Hz)",
        config.hand,
        subs.len(),
        cli.scene_hz
    );
    shutdown.await;
    server.stop().wait().await;
    drop(subs);
    node.stop().await?;
    Ok(())
}
