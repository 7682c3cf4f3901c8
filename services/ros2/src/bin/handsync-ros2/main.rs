//! `handsync-ros2`: handsync ↔ a ROS 2 Allegro hand through zenoh-plugin-ros2dds.
//!
//! - ROS `/joint_states` (`sensor_msgs/msg/JointState`, CDR, on the zenoh key the bridge
//!   routes it to) → `handsync/<hand>/joints/state` (`pb::JointState`, joints mapped by name);
//! - `handsync/<hand>/joints/command` (`pb::TorqueCommand`) → ROS `/<controller>/commands`
//!   (`std_msgs/msg/Float64MultiArray`, CDR, in the controller's joint order);
//! - `contact/*` → `/handsync_ros2/<hand>/contact/<finger>/wrench`
//!   (`geometry_msgs/msg/WrenchStamped`), and contacts, `object/state` and the controller
//!   telemetry's fingertips → `/tf` (`tf2_msgs/msg/TFMessage`), unless `--no-frames`;
//! - no command for `--command-timeout-ms` → one zero-torque command to the controller (an
//!   effort controller holds its last command forever; this stops a hand whose controller
//!   died or whose bus dropped);
//! - every torque sent is clamped into the motors' limits of the hand model
//!   (`models/hand/allegro_left.xml`, ±0.7 N·m), tightened by `--max-torque`: the plant-side
//!   limits the simulator applies, on the way to a real hand (counted on
//!   `handsync_ros2_clamped_total`).
//!
//! A payload that does not decode or a message the mapping refuses is counted
//! (`handsync_ros2_refused_total{direction}`), logged at most once a second and dropped. See
//! services/ros2/README.md.

use anyhow::Context as _;
use clap::Parser;
use handsync_bus::cli::{BusArgs, MetricsArgs, init_logging, shutdown_signal};
use handsync_bus::metrics::{CountedWarning, RefusalCounter};
use handsync_bus::{Node, Qos};
use handsync_proto::v1 as pb;
use handsync_ros2::msgs::{self, RosMessage as _};
use handsync_ros2::{FingerOrder, JointMap, MapError, TorqueLimits};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::Wait as _;

#[derive(Debug, Parser)]
#[command(
    name = "handsync-ros2",
    about = "Maps handsync's joint state and torque commands to an Allegro hand's ROS 2 topics through zenoh-plugin-ros2dds"
)]
struct Cli {
    #[command(flatten)]
    bus: BusArgs,
    #[command(flatten)]
    metrics: MetricsArgs,
    /// The `effort_controllers/JointGroupEffortController` taking the torques: commands go to
    /// `/<name>/commands`.
    #[arg(long, default_value = handsync_ros2::DEFAULT_CONTROLLER)]
    controller_name: String,
    /// Prefix of the ROS joint names (`<prefix>joint00` … `<prefix>joint33`), e.g. `ah_` for
    /// allegro_hand_ros2's V4 description or its `device_prefix`.
    #[arg(long, default_value = "")]
    joint_prefix: String,
    /// Which finger `joint0J` is: `thumb-first` (allegro_hand_ros2: thumb, index, middle,
    /// ring) or `index-first` (index, middle, ring, thumb).
    #[arg(long, default_value = "thumb-first")]
    finger_order: FingerOrder,
    /// The controller's `joints` parameter, comma-separated, when it does not list them
    /// sorted (`joint00,joint01,…,joint33`, the default).
    #[arg(long, value_delimiter = ',')]
    command_joints: Vec<String>,
    /// The bridge's ROS namespace (its `namespace` setting; `/` for none): zenoh keys are
    /// prefixed by it.
    #[arg(long, default_value = "/")]
    ros_namespace: String,
    /// The ROS topic of the joint states.
    #[arg(long, default_value = handsync_ros2::JOINT_STATES_TOPIC)]
    joint_states_topic: String,
    /// Without a handsync command for this long, one zero-torque command goes to the
    /// controller (0: never).
    #[arg(long, default_value_t = 100)]
    command_timeout_ms: u64,
    /// Clamp every torque sent to the controller to |τ| ≤ this (N·m). It only tightens: the
    /// motors' ranges of the hand model (models/hand/allegro_left.xml, ±0.7 N·m, the vendor's
    /// limit) always apply.
    #[arg(long)]
    max_torque: Option<f64>,
    /// Do not publish the contact wrenches and `/tf`.
    #[arg(long)]
    no_frames: bool,
    /// Instance name on the bus (default: the hand's name).
    #[arg(long)]
    instance: Option<String>,
}

/// Refusals of one direction (`from_ros`, `to_ros`, `frames`), on
/// `handsync_ros2_refused_total{direction}`.
fn refusals(node: &Node, direction: &'static str) -> anyhow::Result<RefusalCounter> {
    let counter = node.metrics().counter_with(
        "handsync_ros2_refused_total",
        "Messages handsync-ros2 dropped: undecodable CDR, unknown joints, wrong sizes, NaN",
        &[("direction", direction)],
    )?;
    Ok(RefusalCounter::new(counter, direction))
}

/// The ROS-side publisher of effort commands and the time of the last handsync command.
struct CommandOut {
    publisher: zenoh::pubsub::Publisher<'static>,
    last: Mutex<Option<Instant>>,
    zeroed: std::sync::atomic::AtomicBool,
}

/// The torque limits of the hand model's motors (handsync's joint order), tightened to
/// `max` when given.
fn torque_limits(max: Option<f64>) -> anyhow::Result<TorqueLimits> {
    let model = handsync_hand::HandModel::allegro_left();
    let mut ranges = [(0.0, 0.0); handsync_ros2::mapping::NUM_JOINTS];
    for (f, finger) in handsync_hand::Finger::ALL.into_iter().enumerate() {
        for (j, r) in model.torque_range(finger).into_iter().enumerate() {
            ranges[f * handsync_ros2::mapping::JOINTS_PER_FINGER + j] = r;
        }
    }
    let limits = TorqueLimits::new(ranges).context("the hand model's torque ranges")?;
    match max {
        Some(m) => limits.capped(m).context("--max-torque"),
        None => Ok(limits),
    }
}

impl CommandOut {
    fn send(&self, m: &msgs::Float64MultiArray) -> zenoh::Result<()> {
        self.publisher.put(m.to_cdr()).wait()
    }
}

/// A CDR publisher towards ROS (the bridge routes it when a ROS node subscribes the topic).
async fn ros_publisher(
    node: &Node,
    key: String,
    priority: zenoh::qos::Priority,
    express: bool,
) -> anyhow::Result<zenoh::pubsub::Publisher<'static>> {
    node.session()
        .declare_publisher(key.clone())
        .encoding(zenoh::bytes::Encoding::APPLICATION_CDR)
        .congestion_control(zenoh::qos::CongestionControl::Drop)
        .priority(priority)
        .express(express)
        .await
        .map_err(|e| anyhow::anyhow!("declaring the publisher on {key}: {e}"))
}

fn put(publisher: &zenoh::pubsub::Publisher<'static>, payload: Vec<u8>) {
    if let Err(e) = publisher.put(payload).wait() {
        tracing::warn!(key = %publisher.key_expr(), "publishing to ROS: {e}");
    }
}

/// One transform on `/tf`.
fn put_transform(tf: &zenoh::pubsub::Publisher<'static>, transform: msgs::TransformStamped) {
    let m = msgs::TfMessage {
        transforms: vec![transform],
    };
    put(tf, m.to_cdr());
}

/// Contacts → wrenches and `/tf`; object and fingertips → `/tf`. Keep the subscriptions.
async fn frames(
    node: &Node,
    namespace: &str,
) -> anyhow::Result<Vec<handsync_bus::TypedSubscriber>> {
    use handsync_ros2::frames;
    let keys = node.keys().clone();
    let tf = Arc::new(
        ros_publisher(
            node,
            handsync_ros2::topic_key(namespace, handsync_ros2::TF_TOPIC)?,
            zenoh::qos::Priority::DataHigh,
            false,
        )
        .await?,
    );
    let mut wrenches = Vec::new();
    for f in handsync_bus::FINGERS {
        let topic = handsync_ros2::wrench_topic(keys.hand(), f)?;
        let key = handsync_ros2::topic_key(namespace, &topic)?;
        wrenches.push((
            f,
            ros_publisher(node, key, zenoh::qos::Priority::DataHigh, false).await?,
        ));
    }
    let refusals = Arc::new(refusals(node, "frames")?);
    let mut subs = Vec::new();

    let (t, r) = (tf.clone(), refusals.clone());
    subs.push(
        node.subscribe::<pb::ContactFrame, _>(&keys.contact_all(), move |c, _| {
            match frames::contact_wrench(&c).and_then(|w| Ok((w, frames::contact_transform(&c)?))) {
                Ok(((finger, wrench), transform)) => {
                    if let Some((_, p)) = wrenches.iter().find(|(f, _)| *f == finger) {
                        put(p, wrench.to_cdr());
                    }
                    put_transform(&t, transform);
                }
                Err(e) => r.on(&e),
            }
        })
        .await?,
    );
    let (t, r) = (tf.clone(), refusals.clone());
    subs.push(
        node.subscribe::<pb::ObjectState, _>(&keys.object_state(), move |o, _| {
            match frames::object_transform(&o) {
                Ok(transform) => put_transform(&t, transform),
                Err(e) => r.on(&e),
            }
        })
        .await?,
    );
    let (t, r) = (tf, refusals);
    subs.push(
        node.subscribe::<pb::ControllerTelemetry, _>(&keys.controller_telemetry(), move |m, _| {
            match frames::fingertip_transforms(&m) {
                Ok(tf) if !tf.transforms.is_empty() => put(&t, tf.to_cdr()),
                Ok(_) => {}
                Err(e) => r.on(&e),
            }
        })
        .await?,
    );
    Ok(subs)
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> anyhow::Result<()> {
    init_logging();
    let shutdown = shutdown_signal();
    let cli = Cli::parse();
    let config = cli.bus.resolve()?;
    let instance = cli.instance.clone().unwrap_or_else(|| config.hand.clone());

    let mut map = JointMap::new(&cli.joint_prefix, cli.finger_order)?;
    if !cli.command_joints.is_empty() {
        map = map
            .with_command_joints(&cli.command_joints)
            .context("--command-joints")?;
    }
    let map = Arc::new(map);
    let limits = torque_limits(cli.max_torque)?;
    let state_key = handsync_ros2::topic_key(&cli.ros_namespace, &cli.joint_states_topic)?;
    let command_topic = handsync_ros2::commands_topic(&cli.controller_name)?;
    let command_key = handsync_ros2::topic_key(&cli.ros_namespace, &command_topic)?;

    let node = Node::start(&config, "ros2", &instance).await?;
    let _metrics = cli.metrics.serve(&node).await?;
    let keys = node.keys().clone();

    // ROS → handsync: joint states.
    let states = Arc::new(
        node.publisher::<pb::JointState>(&keys.joints_state(), Qos::Control)
            .await?,
    );
    let state_refusals = refusals(&node, "from_ros")?;
    let m = map.clone();
    let out = states.clone();
    let _state_sub = node
        .session()
        .declare_subscriber(state_key.clone())
        .callback(move |sample| {
            let bytes = sample.payload().to_bytes();
            let mapped = msgs::JointState::from_cdr(&bytes)
                .map_err(|source| MapError::Cdr {
                    ty: msgs::JointState::ROS_TYPE,
                    source,
                })
                .and_then(|js| m.joint_state_from_ros(&js));
            match mapped {
                Ok(js) => {
                    if let Err(e) = out.put_wait(js) {
                        tracing::warn!("publishing the joint state: {e}");
                    }
                }
                Err(e) => state_refusals.on(&e),
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("subscribing to {state_key}: {e}"))?;

    // handsync → ROS: torque commands.
    let publisher = ros_publisher(
        &node,
        command_key.clone(),
        zenoh::qos::Priority::RealTime,
        true,
    )
    .await?;
    let commands = Arc::new(CommandOut {
        publisher,
        last: Mutex::new(None),
        zeroed: std::sync::atomic::AtomicBool::new(false),
    });
    let command_refusals = refusals(&node, "to_ros")?;
    let clamps = CountedWarning::new(
        node.metrics().counter(
            "handsync_ros2_clamped_total",
            "Torque values handsync-ros2 clamped into the hand's limits before sending them to ROS",
        )?,
        "a torque command beyond the hand's limits",
    );
    let m = map.clone();
    let c = commands.clone();
    let _command_sub = node
        .subscribe::<pb::TorqueCommand, _>(&keys.joints_command(), move |cmd, _| {
            match m.command_to_ros_limited(&cmd, &limits) {
                Ok((out, clamped)) => {
                    if clamped > 0 {
                        clamps.on(clamped as u64, &format_args!("{clamped} value(s) clamped"));
                    }
                    if let Err(e) = c.send(&out) {
                        tracing::warn!("publishing the effort command: {e}");
                        return;
                    }
                    if let Ok(mut last) = c.last.lock() {
                        *last = Some(Instant::now());
                    }
                    c.zeroed.store(false, std::sync::atomic::Ordering::Relaxed);
                }
                Err(e) => command_refusals.on(&e),
            }
        })
        .await?;

    // The command watchdog: a stale command is replaced by zero torque, once.
    let watchdog = (cli.command_timeout_ms > 0).then(|| {
        let timeout = Duration::from_millis(cli.command_timeout_ms);
        let c = commands.clone();
        tokio::spawn(async move {
            let mut tick = tokio::time::interval((timeout / 4).max(Duration::from_millis(1)));
            loop {
                tick.tick().await;
                let stale = c
                    .last
                    .lock()
                    .ok()
                    .and_then(|l| *l)
                    .is_some_and(|t| t.elapsed() >= timeout);
                if stale && !c.zeroed.swap(true, std::sync::atomic::Ordering::Relaxed) {
                    let zero = msgs::Float64MultiArray {
                        data: vec![0.0; handsync_ros2::mapping::NUM_JOINTS],
                        ..Default::default()
                    };
                    match c.send(&zero) {
                        Ok(()) => tracing::warn!(
                            "no torque command for {} ms: zero torque sent to the controller",
                            timeout.as_millis()
                        ),
                        Err(e) => tracing::warn!("sending zero torque: {e}"),
                    }
                }
            }
        })
    });

    let _frames = if cli.no_frames {
        Vec::new()
    } else {
        frames(&node, &cli.ros_namespace).await?
    };

    println!(
        "handsync ros2: hand {}: ROS {} (zenoh key {state_key}) → {}; {} → ROS {command_topic} (zenoh key {command_key}); joints {}; torques clamped to [{}, {}] N·m (joint 0){}",
        config.hand,
        cli.joint_states_topic,
        keys.joints_state(),
        keys.joints_command(),
        map.command_joints().join(","),
        limits.range(0).0,
        limits.range(0).1,
        if cli.command_timeout_ms > 0 {
            format!(
                "; zero torque after {} ms without a command",
                cli.command_timeout_ms
            )
        } else {
            "; no command timeout".to_string()
        }
    );
    shutdown.await;
    if let Some(w) = watchdog {
        w.abort();
    }
    node.stop().await?;
    Ok(())
}
