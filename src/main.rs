use anyhow::Result;
use clap::{Parser, Subcommand};
use handsync::launcher::{self, DEMO_SERVICES, LaunchOptions, ServiceSpec};
use handsync::{echo, lab, ping, record};
use handsync_bus::cli::{BusArgs, init_logging};
use std::time::Duration;

/// handsync: adaptive fingers coordination for a robotic hand, as services on a zenoh bus.
#[derive(Parser)]
#[command(name = "handsync", version, about)]
struct Cli {
    #[command(flatten)]
    bus: BusArgs,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect and measure the bus.
    Bus {
        #[command(subcommand)]
        command: BusCommand,
    },
    /// Start every built service on the embedded default bus (the simulated hand) and supervise them.
    Demo {
        /// Stop after this many seconds (default: run until Ctrl-C).
        #[arg(long)]
        duration: Option<f64>,
        /// Scene of the simulated hand.
        #[arg(long, default_value = "cuboid")]
        scene: String,
        /// Only these services (default: all that are built).
        #[arg(long, value_delimiter = ',')]
        services: Vec<String>,
        /// Where the monitor serves its dashboard.
        #[arg(long, default_value = "127.0.0.1:8080")]
        monitor_http: std::net::SocketAddr,
    },
    /// Run one of the paper's experiments against the services: `handsync lab wrist-rotation`
    /// (Table I, Fig 12) or `handsync lab in-hand` (Table II, Fig 15).
    Lab(Box<lab::LabArgs>),
    /// Record every handsync message (with its protobuf schema) into an MCAP file.
    Record {
        /// Output MCAP file.
        #[arg(long, default_value = "run.mcap")]
        out: std::path::PathBuf,
        /// Key expression to record.
        #[arg(long, default_value = "handsync/**")]
        key: String,
        /// Stop after N messages.
        #[arg(long)]
        count: Option<u64>,
        /// Stop after this many seconds.
        #[arg(long)]
        duration: Option<f64>,
    },
    /// Republish a recording on its recorded keys, at the recorded rate (or faster).
    Replay {
        /// The MCAP file.
        path: std::path::PathBuf,
        /// Speed factor: 1 = recorded rate, 0 = as fast as possible.
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Also republish the command keys (torque commands, task goals and plans, grasp
        /// plans and solve requests, sim disturbances and wrist profiles), left out by default
        /// so that a replay next to a live hand cannot drive it.
        #[arg(long)]
        include_commands: bool,
    },
    /// The tactile service's tools: `handsync tactile train --data FILE` (Table IV report).
    Tactile {
        /// Arguments of `handsync-tactile` (e.g. `train --data ../shared/data/biotac/trial1.csv`).
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Segment demonstrations with the sticky HDP-HMM: `handsync segment --demo synthetic`.
    Segment {
        /// Arguments of `handsync-segmenter segment`.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Run one service in the foreground: `handsync run sim --scene cuboid`.
    Run {
        /// Service name (sim, controller, grasp, tactile, segmenter, monitor).
        service: String,
        /// Arguments passed to the service.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
}

#[derive(Subcommand)]
enum BusCommand {
    /// Print decoded messages on a key (wildcards allowed), like `ros2 topic echo`.
    Echo {
        /// Key expression, e.g. handsync/left/joints/state or handsync/left/**.
        key: String,
        /// Stop after N messages.
        #[arg(long)]
        count: Option<u64>,
        /// One JSON object per line.
        #[arg(long)]
        json: bool,
        /// Give up after this many seconds.
        #[arg(long)]
        timeout: Option<f64>,
    },
    /// Measure joint-state round trips through zenoh against a `bus pong` responder.
    Ping {
        /// Round trips measured.
        #[arg(long, default_value_t = 1000)]
        count: usize,
        /// Unmeasured round trips first.
        #[arg(long, default_value_t = 100)]
        warmup: usize,
        /// Use a responder already on the bus instead of starting one.
        #[arg(long)]
        remote: bool,
    },
    /// Echo every ping back (the responder for `bus ping`).
    Pong,
}

#[tokio::main]
async fn main() -> Result<()> {
    init_logging();
    let cli = Cli::parse();
    let bus = cli.bus.resolve()?;
    match cli.command {
        Command::Bus {
            command:
                BusCommand::Echo {
                    key,
                    count,
                    json,
                    timeout,
                },
        } => {
            let opts = echo::EchoOptions {
                key,
                count,
                json,
                timeout: timeout.map(Duration::from_secs_f64),
            };
            let (printed, bad) = echo::run(&bus, opts).await?;
            if bad > 0 {
                eprintln!("{printed} messages, {bad} could not be decoded");
            }
        }
        Command::Bus {
            command:
                BusCommand::Ping {
                    count,
                    warmup,
                    remote,
                },
        } => {
            let mut cfg = bus.clone();
            let _child = if remote {
                None
            } else {
                let port = handsync_bus::testing::free_port()?;
                let endpoint = format!("tcp/127.0.0.1:{port}");
                let child = tokio::process::Command::new(std::env::current_exe()?)
                    .args(["--hand", &bus.hand, "--listen", &endpoint, "bus", "pong"])
                    .env("HANDSYNC_ZENOH_CONNECT", "")
                    .kill_on_drop(true)
                    .spawn()?;
                cfg.layer.connect = Some(vec![endpoint]);
                cfg.layer.listen = Some(vec![]);
                Some(child)
            };
            let r = ping::ping(&cfg, count, warmup, Duration::from_secs(10)).await?;
            println!(
                "joint-state round trip through zenoh ({}):",
                if remote {
                    "remote responder"
                } else {
                    "responder in a child process"
                }
            );
            println!("{}", handsync_bus::Percentiles::header());
            println!("{}", r.rtt.row("rtt"));
            if r.lost > 0 {
                println!("lost: {}", r.lost);
            }
        }
        Command::Bus {
            command: BusCommand::Pong,
        } => ping::pong(&bus).await?,
        Command::Demo {
            duration,
            scene,
            services,
            monitor_http,
        } => {
            let names: Vec<String> = if services.is_empty() {
                DEMO_SERVICES.iter().map(|s| s.to_string()).collect()
            } else {
                services
            };
            let tactile_built = names.iter().any(|n| n == "tactile")
                && launcher::service_binary("tactile")?.is_some();
            let specs = names
                .into_iter()
                .map(|name| {
                    let args = match name.as_str() {
                        "sim" => vec!["--scene".to_string(), scene.clone()],
                        // Without the tactile service, plan from the sim's ground-truth contacts.
                        "grasp" if !tactile_built => vec!["--ground-truth-contacts".to_string()],
                        "monitor" => vec!["--http".to_string(), monitor_http.to_string()],
                        _ => vec![],
                    };
                    ServiceSpec { name, args }
                })
                .collect();
            let opts = LaunchOptions {
                duration: duration.map(Duration::from_secs_f64),
                dashboard: Some(format!("http://{monitor_http}/")),
                ..Default::default()
            };
            launcher::launch(&bus, specs, opts).await?;
        }
        Command::Record {
            out,
            key,
            count,
            duration,
        } => {
            let opts = record::RecordOptions {
                out: out.clone(),
                key,
                count,
                duration: duration.map(Duration::from_secs_f64),
            };
            let stats = record::record(&bus, opts).await?;
            println!(
                "recorded {} messages on {} keys into {} ({} samples outside the contract skipped, {} received)",
                stats.messages,
                stats.per_topic.len(),
                out.display(),
                stats.skipped,
                stats.received
            );
            for (topic, n) in &stats.per_topic {
                println!("  {n:>8}  {topic}");
            }
        }
        Command::Lab(args) => lab::lab(&args, &bus).await?,
        Command::Replay {
            path,
            speed,
            include_commands,
        } => {
            let opts = record::ReplayOptions {
                path,
                speed,
                include_commands,
            };
            let stats = record::replay(&bus, opts).await?;
            println!(
                "replayed {} messages ({} on command keys left out{})",
                stats.sent,
                stats.commands_left_out,
                if stats.commands_left_out > 0 {
                    "; --include-commands replays them"
                } else {
                    ""
                }
            );
        }
        Command::Tactile { args } => {
            let code = launcher::run_one("tactile", &cli.bus.layer()?, &args).await?;
            std::process::exit(code);
        }
        Command::Segment { args } => {
            let args: Vec<String> = std::iter::once("segment".to_string()).chain(args).collect();
            let code = launcher::run_one("segmenter", &cli.bus.layer()?, &args).await?;
            std::process::exit(code);
        }
        Command::Run { service, args } => {
            let _rendezvous = launcher::host_rendezvous(&bus).await;
            let code = launcher::run_one(&service, &cli.bus.layer()?, &args).await?;
            std::process::exit(code);
        }
    }
    Ok(())
}
