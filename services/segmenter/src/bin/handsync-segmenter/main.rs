//! `handsync-segmenter`: the segmentation job service (no subcommand, or `serve`), a local
//! `segment`, and `submit` / `cancel` clients. See the crate README, "Service".

mod client;
mod coordinator;
mod dispatch;
mod local;
mod outcome;
mod wire;
mod worker;

use handsync_bus::zenoh;
use std::path::PathBuf;
use std::sync::Arc;

use clap::{Parser, Subcommand};
use handsync_bus::Node;
use handsync_bus::cli::{BusArgs, init_logging, shutdown_signal};

#[derive(Parser)]
#[command(
    name = "handsync-segmenter",
    about = "Sticky HDP-HMM segmentation jobs"
)]
struct Cli {
    #[command(flatten)]
    bus: BusArgs,
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    serve: ServeArgs,
}

#[derive(Debug, Clone, clap::Args)]
struct ServeArgs {
    /// Instance name (worker id on the bus; default seg-<pid>).
    #[arg(long, global = true)]
    instance: Option<String>,
    /// Where finished jobs are written as <job_id>.json.
    #[arg(long, default_value = "models/plans", global = true)]
    plans_dir: PathBuf,
    /// Trials this worker runs at once (default: available cores).
    #[arg(long, global = true)]
    threads: Option<usize>,
    /// Trials a coordinator keeps in flight per worker.
    #[arg(long, default_value_t = 2, global = true)]
    slots_per_worker: usize,
}

#[derive(Subcommand)]
enum Command {
    /// Serve jobs and run trials (the default).
    Serve,
    /// Segment demonstrations on this machine, no bus.
    Segment(local::JobArgs),
    /// Send a job to the segmenters on the bus and follow it.
    Submit(client::SubmitArgs),
    /// Cancel a job.
    Cancel {
        /// The job id.
        job_id: String,
    },
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    init_logging();
    let cli = Cli::parse();
    match &cli.command {
        Some(Command::Segment(args)) => {
            local::segment_locally(args)?;
            Ok(())
        }
        Some(Command::Submit(args)) => {
            let session = open(&cli.bus).await?;
            let r = client::submit(&session, args).await;
            let _ = session.close().await;
            r
        }
        Some(Command::Cancel { job_id }) => {
            let session = open(&cli.bus).await?;
            let r = client::cancel(&session, job_id).await;
            let _ = session.close().await;
            r
        }
        None | Some(Command::Serve) => {
            // Installed before start-up: a SIGTERM while the node starts still stops cleanly.
            let shutdown = shutdown_signal();
            serve(&cli.bus, &cli.serve, shutdown).await
        }
    }
}

async fn open(bus: &BusArgs) -> anyhow::Result<zenoh::Session> {
    let config = bus.resolve()?;
    zenoh::open(config.to_zenoh()?)
        .await
        .map_err(|e| anyhow::anyhow!("opening the zenoh session: {e}"))
}

async fn serve(
    bus: &BusArgs,
    args: &ServeArgs,
    shutdown: impl std::future::Future<Output = ()>,
) -> anyhow::Result<()> {
    let config = bus.resolve()?;
    let instance = args
        .instance
        .clone()
        .unwrap_or_else(|| format!("seg-{}", std::process::id()));
    handsync_bus::check_part(&instance)?;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let node = Arc::new(Node::start(&config, "segmenter", &instance).await?);
    let cancels = worker::CancelFlags::default();
    let mut tasks = vec![worker::serve(node.session(), &instance, threads, cancels.clone()).await?];
    let coordinator = coordinator::Coordinator::new(
        node.clone(),
        &instance,
        args.plans_dir.clone(),
        args.slots_per_worker,
        cancels.clone(),
    );
    tasks.extend(coordinator.serve().await?);
    // Announced only once the run queryable exists, so a coordinator never queries too early.
    let token = node
        .session()
        .liveliness()
        .declare_token(worker::worker_alive(&instance))
        .await
        .map_err(|e| anyhow::anyhow!("declaring the worker token: {e}"))?;
    tracing::info!(%instance, threads, "segmenter serving");
    shutdown.await;
    tracing::info!("stopping");
    // Running trials stop at their next sweep (their coordinators re-run them elsewhere).
    cancels.cancel_all();
    let _ = token.undeclare().await;
    for t in &tasks {
        t.abort();
    }
    drop(coordinator);
    match Arc::try_unwrap(node) {
        Ok(node) => node.stop().await?,
        Err(node) => {
            let _ = node.session().close().await;
        }
    }
    Ok(())
}
