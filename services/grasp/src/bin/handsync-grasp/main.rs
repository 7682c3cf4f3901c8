//! `handsync-grasp`: the grasp optimisation of Section VI-A/B on the bus.
//!
//! Subscribes to contact frames (`contact/*`, or `debug/contact/*` with
//! `--ground-truth-contacts`), joint state (fingertip FK), object state and task goals; re-solves
//! the force-closure LP (Eq. 15) on each new contact set, at most at `--rate-hz`, and publishes
//! the GraspPlan on `grasp/plan`; answers GraspProblem queries on `grasp/solve`.
//! See services/grasp/README.md.

mod clock;
mod inputs;
mod query;
mod rejects;
mod settings;
mod stream;
mod wire;

use clap::Parser;
use handsync_bus::Node;
use handsync_bus::cli::{BusArgs, init_logging, shutdown_signal};
use handsync_proto::v1 as pb;

#[derive(Debug, Parser)]
#[command(
    name = "handsync-grasp",
    about = "Grasp optimisation service (force closure, Eq. 15-17)"
)]
struct Cli {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    metrics: handsync_bus::cli::MetricsArgs,
    #[command(flatten)]
    grasp: settings::GraspArgs,
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    init_logging();
    // Installed first: a SIGTERM during start-up still gets the clean stop.
    let shutdown = shutdown_signal();
    let cli = Cli::parse();
    let settings = settings::Settings::from_args(&cli.grasp)?;
    let config = cli.bus.resolve()?;
    let node = Node::start(&config, "grasp", &cli.grasp.instance).await?;
    let _metrics = cli.metrics.serve(&node).await?;
    let keys = node.keys().clone();
    let shape = match &cli.grasp.shape_contacts {
        Some(name) => Some(inputs::ShapeSource {
            shape: settings::known_shape(name)
                .ok_or_else(|| anyhow::anyhow!("--shape-contacts {name}: no known shape"))?
                .validated()?,
            tolerance: settings::positive_mm(cli.grasp.shape_tolerance_mm, "shape-tolerance-mm")?,
            fresh: settings.stream.stale_after,
        }),
        None => None,
    };
    let shared = inputs::Shared::new(clock::StreamClock::named(&cli.grasp.clock)?, shape);

    let contact_key = if shape.is_some() {
        format!(
            "the {}'s shape, {} and {}",
            cli.grasp.shape_contacts.as_deref().unwrap_or("object"),
            keys.object_state(),
            keys.joints_state()
        )
    } else if cli.grasp.ground_truth_contacts {
        keys.debug_contact_all()
    } else {
        keys.contact_all()
    };
    let s = shared.clone();
    let _contacts = match shape {
        Some(_) => None,
        None => Some(
            node.subscribe::<pb::ContactFrame, _>(&contact_key, move |m, k| s.on_contact(m, k))
                .await?,
        ),
    };
    let s = shared.clone();
    let _joints = node
        .subscribe::<pb::JointState, _>(&keys.joints_state(), move |m, _| s.on_joint_state(m))
        .await?;
    let s = shared.clone();
    let _object = node
        .subscribe::<pb::ObjectState, _>(&keys.object_state(), move |m, _| s.on_object_state(m))
        .await?;
    let s = shared.clone();
    let _goal = node
        .subscribe::<pb::TaskGoal, _>(&keys.task_goal(), move |m, _| s.on_task_goal(m))
        .await?;
    tracing::info!(
        "grasp service up: contacts from {contact_key}, plans on {}, queries on {}",
        keys.grasp_plan(),
        keys.grasp_solve()
    );

    let source = node.source();
    let solve_key = keys.grasp_solve();
    let result = tokio::select! {
        _ = shutdown => Ok(()),
        r = stream::run(&node, &shared, settings) => r,
        r = query::serve(node.session(), &solve_key, &settings, &source) => r,
    };
    drop((_contacts, _joints, _object, _goal));
    node.stop().await?;
    result
}
