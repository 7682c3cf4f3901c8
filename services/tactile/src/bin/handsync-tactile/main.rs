//! `handsync-tactile`: the tactile service (raw BioTac frames + joint state → contact frames in
//! the palm frame, Eq. 28) and `handsync-tactile train` (Table IV report, model saved).

mod service;
mod train_cli;

use clap::{Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "handsync-tactile",
    about = "BioTac electrodes → contact frames (Appendix C, Eq. 28)"
)]
struct Cli {
    #[command(flatten)]
    bus: handsync_bus::cli::BusArgs,
    #[command(flatten)]
    service: service::ServiceArgs,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Train the contact-normal network and print the Table IV report.
    Train(train_cli::TrainArgs),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Some(Command::Train(args)) => {
            let outcome = train_cli::run_train(&args)?;
            println!("{}", outcome.report.to_table());
            if let Some(path) = outcome.saved {
                println!("model saved: {}", path.display());
            }
            Ok(())
        }
        None => {
            handsync_bus::cli::init_logging();
            let runtime = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()?;
            runtime.block_on(service::run(cli.bus, cli.service))
        }
    }
}
