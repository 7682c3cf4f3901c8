//! The bus wiring: raw tactile frames (all fingers) and joint state in, one ContactFrame per
//! tactile frame out on `keys.contact(finger)`, in the palm frame.

use std::path::PathBuf;

use anyhow::Context;
use handsync_bus::{Keys, Node, Qos, ServiceState, TypedPublisher};
use handsync_hand::HandModel;
use handsync_proto::v1::{ContactFrame, ContactStatus, Finger, JointState, TactileFrame, Vec3};
use handsync_tactile::{
    ContactEstimate, ContactEstimator, ELECTRODE_COUNT, EstimatorConfig, NormalModel, Rejection,
    SavedModel, TorchScriptModel,
};
use nalgebra::SVector;

#[derive(Debug, Clone, clap::Args)]
pub struct ServiceArgs {
    /// Model metadata JSON (tch VarStore model; default: models/tactile/synthetic.json).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Use a TorchScript module exported from PyTorch instead (input: centred electrodes).
    #[arg(long, conflicts_with = "model")]
    torchscript: Option<PathBuf>,
    /// Pressure rise over rest (raw units) that means contact.
    #[arg(long, default_value_t = EstimatorConfig::default().contact_threshold)]
    contact_threshold: f64,
    /// Instance name (health and liveliness).
    #[arg(long, default_value = "main")]
    instance: String,
    /// libtorch intra-op threads for the network (1: one frame is a batch of one, which a
    /// second thread does not speed up, and on a busy machine the threads' hand-offs made
    /// the service fall behind the frames: it published a third of the contacts; see
    /// services/tactile/README.md).
    #[arg(long, default_value_t = 1)]
    threads: usize,
}

/// Frames this service rejected itself (the typed subscriber already counts undecodable and
/// invalid payloads, e.g. NaN electrodes or wrong sizes).
#[derive(Debug, Default)]
struct Rejected {
    out_of_range: u64,
    other: u64,
    finger_mismatch: u64,
    no_joint_state: u64,
    logged_at: u64,
}

impl Rejected {
    fn total(&self) -> u64 {
        self.out_of_range + self.other + self.finger_mismatch + self.no_joint_state
    }

    /// Logs the first rejection of a burst and then every 100th.
    fn note(&mut self, why: &str) {
        let total = self.total();
        if total == 1 || total >= self.logged_at + 100 {
            tracing::warn!("rejected tactile frame ({total} so far): {why}");
            self.logged_at = total;
        }
    }

    fn detail(&self) -> String {
        format!(
            "rejected: {} out of range, {} finger mismatch, {} before joint state, {} other",
            self.out_of_range, self.finger_mismatch, self.no_joint_state, self.other
        )
    }
}

fn load_estimator(args: &ServiceArgs) -> anyhow::Result<ContactEstimator> {
    let hand = HandModel::allegro_left();
    let config = EstimatorConfig {
        contact_threshold: args.contact_threshold,
        ..Default::default()
    };
    if let Some(ts) = &args.torchscript {
        let model = TorchScriptModel::load(ts)
            .with_context(|| format!("loading TorchScript {}", ts.display()))?;
        tracing::info!("TorchScript model {}", ts.display());
        return Ok(ContactEstimator::new(
            Box::new(model),
            hand,
            config,
            None,
            None,
        ));
    }
    let path = args
        .model
        .clone()
        .unwrap_or_else(|| crate::train_cli::default_model_dir().join("synthetic.json"));
    let saved =
        SavedModel::load(&path).with_context(|| format!("loading model {}", path.display()))?;
    let rest = saved.metadata.electrode_rest.as_ref().map(|r| {
        let mut a = [0.0; ELECTRODE_COUNT];
        for (x, v) in a.iter_mut().zip(r) {
            *x = f64::from(*v);
        }
        a
    });
    tracing::info!(
        "model {} ({}, data {}{})",
        path.display(),
        saved.metadata.architecture,
        saved.metadata.data_source,
        if saved.metadata.synthetic_data {
            ", SYNTHETIC"
        } else {
            ""
        }
    );
    let model: Box<dyn NormalModel + Send> = Box::new(saved.net);
    Ok(ContactEstimator::new(
        model,
        hand,
        config,
        rest,
        saved.metadata.pressure_rest,
    ))
}

pub async fn run(bus: handsync_bus::cli::BusArgs, args: ServiceArgs) -> anyhow::Result<()> {
    if args.threads == 0 {
        anyhow::bail!("--threads must be at least 1");
    }
    tch::set_num_threads(args.threads as i32);
    let mut estimator = load_estimator(&args)?;
    let config = bus.resolve()?;
    let node = Node::start(&config, "tactile", &args.instance).await?;
    let keys: Keys = node.keys().clone();
    let mut publishers: Vec<TypedPublisher<ContactFrame>> = Vec::with_capacity(4);
    for f in handsync_bus::FINGERS {
        publishers.push(node.publisher(&keys.contact(f), Qos::Stream).await?);
    }
    let (_joints_sub, mut joints) = node
        .subscribe_latest::<JointState, [f64; 16]>(&keys.joints_state(), [0.0; 16], |m| {
            let mut q = [0.0; 16];
            q.copy_from_slice(&m.position);
            Some(q)
        })
        .await?;
    let (_tactile_sub, mut frames) = node
        .subscribe_channel::<TactileFrame>(&keys.tactile_raw_all(), 64)
        .await?;
    let raw_keys: Vec<String> = handsync_bus::FINGERS
        .iter()
        .map(|&f| keys.tactile_raw(f))
        .collect();
    node.set_state(ServiceState::Running, "");
    tracing::info!("tactile service up on {}", keys.tactile_raw_all());

    let mut rejected = Rejected::default();
    let mut q = [0.0; 16];
    let shutdown = handsync_bus::cli::shutdown_signal();
    tokio::pin!(shutdown);
    loop {
        let (key, frame) = tokio::select! {
            _ = &mut shutdown => break,
            next = frames.recv() => match next {
                Some(v) => v,
                None => break,
            },
        };
        // The key names the finger; a frame that says otherwise is rejected.
        let Some(slot) = raw_keys.iter().position(|k| *k == key) else {
            rejected.other += 1;
            rejected.note(&format!("unexpected key {key}"));
            continue;
        };
        let finger = handsync_bus::FINGERS[slot];
        if frame.finger != Finger::Unspecified as i32 && frame.finger != finger as i32 {
            rejected.finger_mismatch += 1;
            rejected.note(&format!("frame on {key} says finger {}", frame.finger));
            node.set_state(ServiceState::Running, &rejected.detail());
            continue;
        }
        joints.read_into(&mut q);
        if joints.writes() == 0 {
            rejected.no_joint_state += 1;
            rejected.note("no joint state yet (forward kinematics needs it)");
            node.set_state(ServiceState::Running, &rejected.detail());
            continue;
        }
        let Some(hf) = finger.hand() else {
            continue;
        };
        let qf: SVector<f64, 4> = HandModel::finger_joints(&SVector::from(q), hf);
        let mut msg = ContactFrame {
            header: frame.header.clone(),
            finger: finger as i32,
            frame: "palm".into(),
            ..Default::default()
        };
        if let Some(h) = msg.header.as_mut() {
            h.sequence = 0; // the publisher numbers its own messages; stamp and clock are kept
            h.source.clear();
        }
        match estimator.step(hf, &frame.electrodes, frame.pressure, &qf) {
            Ok(ContactEstimate::NoContact) => {
                msg.status = ContactStatus::NoContact as i32;
            }
            Ok(ContactEstimate::InContact { frame: c, .. }) => {
                msg.status = ContactStatus::InContact as i32;
                msg.point = Some(Vec3::from(&c.point));
                msg.normal = Some(Vec3::from(&c.normal));
                msg.tangent = Some(Vec3::from(&c.tangent));
                msg.bitangent = Some(Vec3::from(&c.bitangent));
            }
            Err(why) => {
                match why {
                    Rejection::OutOfRange { .. } => rejected.out_of_range += 1,
                    _ => rejected.other += 1,
                }
                rejected.note(&format!("{key}: {why}"));
                node.set_state(ServiceState::Running, &rejected.detail());
                continue;
            }
        }
        if let Err(e) = publishers[slot].put(msg).await {
            tracing::debug!("contact publish failed: {e}");
        }
    }
    tracing::info!("tactile service stopping ({})", rejected.detail());
    node.stop().await?;
    Ok(())
}
