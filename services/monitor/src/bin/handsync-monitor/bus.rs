//! The bus side of the monitor: every subscription feeding the aggregator, and the publisher
//! of operator commands.

use handsync_bus::{Node, TypedPublisher, TypedSubscriber, segmenter};
use handsync_monitor::Aggregator;
use handsync_monitor::commands::Command;
use handsync_monitor::services::parse_alive_key;
use handsync_proto::v1 as pb;
use std::sync::{Arc, Mutex};
use std::time::Instant;
use zenoh::sample::SampleKind;

/// Everything subscribed; dropping it unsubscribes.
pub struct Subscriptions {
    _typed: Vec<TypedSubscriber>,
    _liveliness: Vec<zenoh::pubsub::Subscriber<()>>,
}

type Shared = Arc<Mutex<Aggregator>>;

fn with(agg: &Shared, f: impl FnOnce(&mut Aggregator)) {
    if let Ok(mut a) = agg.lock() {
        f(&mut a);
    }
}

/// Subscribes to telemetry, plans, contacts, object, goals, health, job progress and
/// liveliness.
pub async fn subscribe(node: &Node, agg: &Shared) -> anyhow::Result<Subscriptions> {
    let k = node.keys().clone();
    let mut typed = Vec::new();
    let a = agg.clone();
    typed.push(
        node.subscribe::<pb::ControllerTelemetry, _>(&k.controller_telemetry(), move |m, _| {
            with(&a, |g| g.on_telemetry(m, Instant::now()))
        })
        .await?,
    );
    let a = agg.clone();
    typed.push(
        node.subscribe::<pb::GraspPlan, _>(&k.grasp_plan(), move |m, _| {
            with(&a, |g| g.on_grasp_plan(m, Instant::now()))
        })
        .await?,
    );
    for (key, gt) in [(k.contact_all(), false), (k.debug_contact_all(), true)] {
        let a = agg.clone();
        typed.push(
            node.subscribe::<pb::ContactFrame, _>(&key, move |m, _| {
                with(&a, |g| g.on_contact(m, gt, Instant::now()))
            })
            .await?,
        );
    }
    let a = agg.clone();
    typed.push(
        node.subscribe::<pb::ObjectState, _>(&k.object_state(), move |m, _| {
            with(&a, |g| g.on_object(m, Instant::now()))
        })
        .await?,
    );
    let a = agg.clone();
    typed.push(
        node.subscribe::<pb::TaskGoal, _>(&k.task_goal(), move |m, _| with(&a, |g| g.on_goal(m)))
            .await?,
    );
    let a = agg.clone();
    typed.push(
        node.subscribe::<pb::Health, _>(&k.health_all(), move |m, _| {
            with(&a, |g| g.on_health(m, Instant::now()))
        })
        .await?,
    );
    let a = agg.clone();
    typed.push(
        node.subscribe::<pb::LabStatus, _>(&k.lab_status(), move |m, _| {
            with(&a, |g| g.on_lab_status(m, Instant::now()))
        })
        .await?,
    );
    let a = agg.clone();
    typed.push(
        node.subscribe::<pb::JobProgress, _>(
            &format!(
                "{}/*/progress",
                segmenter::jobs_all().trim_end_matches("/**")
            ),
            move |m, _| with(&a, |g| g.on_job_progress(m, Instant::now())),
        )
        .await?,
    );
    let mut liveliness = Vec::new();
    for key in [k.alive_all(), segmenter::workers_alive()] {
        let a = agg.clone();
        let sub = node
            .session()
            .liveliness()
            .declare_subscriber(key)
            .history(true)
            .callback(move |s| {
                if let Some((service, instance)) = parse_alive_key(s.key_expr().as_str()) {
                    let alive = s.kind() == SampleKind::Put;
                    with(&a, |g| g.on_alive(&service, &instance, alive));
                }
            })
            .await
            .map_err(|e| anyhow::anyhow!("liveliness subscriber: {e}"))?;
        liveliness.push(sub);
    }
    Ok(Subscriptions {
        _typed: typed,
        _liveliness: liveliness,
    })
}

/// Publishes accepted operator commands until the channel closes.
pub async fn publish_commands(
    goals: TypedPublisher<pb::TaskGoal>,
    disturbances: TypedPublisher<pb::Disturbance>,
    mut rx: tokio::sync::mpsc::Receiver<Command>,
) {
    while let Some(cmd) = rx.recv().await {
        let what = cmd.describe();
        let r = match cmd {
            Command::Goal(g) => goals.put(g).await,
            Command::Disturbance(d) => disturbances.put(d).await,
        };
        if let Err(e) = r {
            tracing::warn!("publishing {what} failed: {e}");
        }
    }
}
