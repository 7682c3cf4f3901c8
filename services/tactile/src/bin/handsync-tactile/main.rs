//! `handsync-tactile`: the tactile service (raw BioTac frames + joint state → contact frames in
//! the palm frame, Eq. 28), `handsync-tactile train` (Table IV report, model saved) and
//! `handsync-tactile eval` (a saved model's angle error on any recording).

mod eval_cli;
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
    /// Angle error of a saved model on a recording: mean, sd, median, p90, histogram PNG.
    Eval(eval_cli::EvalArgs),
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
        Some(Command::Eval(args)) => eval_cli::run_eval(&args).map(|_| ()),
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
