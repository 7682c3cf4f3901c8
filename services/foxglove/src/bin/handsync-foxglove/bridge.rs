//! The bus side: one typed subscription per pass-through channel; each accepted message is
//! logged on its Foxglove channel as it is (re-encoded protobuf) and, for the sources that
//! feed the 3-D panel, mapped onto `/tf` and `/scene` at most `--scene-hz` per stream.
//!
//! A payload that does not decode or validate is counted, logged once per burst and dropped
//! by [`handsync_bus::TypedSubscriber`]; a valid message the mapping refuses
//! ([`handsync_foxglove::MapError`]) is counted (`handsync_foxglove_refused_total`), logged at
//! most once a second and dropped from `/tf` and `/scene` (its pass-through still goes).

use foxglove::messages::{FrameTransforms, SceneUpdate};
use foxglove::{Channel, ChannelBuilder, Context, RawChannel};
use handsync_bus::metrics::RefusalCounter;
use handsync_bus::{BusMessage, Node, TypedSubscriber};
use handsync_foxglove::channels::{self, Passthrough, SCENE_TOPIC, Source, TF_TOPIC};
use handsync_foxglove::{MapResult, Throttle, frames, scene};
use handsync_proto::v1 as pb;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// The derived channels and what feeds them.
pub struct Bridge {
    ctx: Arc<Context>,
    tf: Channel<FrameTransforms>,
    scene: Channel<SceneUpdate>,
    refusals: RefusalCounter,
    scene_hz: f64,
    channels: Vec<Passthrough>,
}

/// One derived stream: its own throttle.
type Gate = Arc<Mutex<Throttle>>;

impl Bridge {
    /// The `/tf` and `/scene` channels on `ctx` and the pass-through table of `node`'s hand.
    pub fn new(ctx: &Arc<Context>, node: &Node, scene_hz: f64) -> anyhow::Result<Arc<Self>> {
        Ok(Arc::new(Self {
            ctx: ctx.clone(),
            tf: ChannelBuilder::new(TF_TOPIC)
                .context(ctx)
                .build::<FrameTransforms>(),
            scene: ChannelBuilder::new(SCENE_TOPIC)
                .context(ctx)
                .build::<SceneUpdate>(),
            refusals: RefusalCounter::new(
                node.metrics().counter(
                    "handsync_foxglove_refused_total",
                    "Valid handsync messages the 3-D mapping refused (NaN, missing field, unknown finger)",
                )?,
                "not drawn in the 3-D panel",
            ),
            scene_hz,
            channels: channels::passthrough(node.keys()),
        }))
    }

    fn gate(&self) -> Gate {
        Arc::new(Mutex::new(Throttle::per_second(self.scene_hz)))
    }

    fn raw(&self, p: &Passthrough) -> anyhow::Result<Arc<RawChannel>> {
        Ok(ChannelBuilder::new(p.topic.clone())
            .schema(channels::protobuf_schema(p.source.type_name()))
            .message_encoding(channels::PROTOBUF)
            .context(&self.ctx)
            .build_raw()?)
    }

    /// Logs `r` on `ch` when it mapped, counts it when it did not.
    fn emit<T: foxglove::Encode>(&self, ch: &Channel<T>, topic: &str, r: MapResult<T>) {
        match r {
            Ok(m) => ch.log(&m),
            Err(e) => self.refusals.on(&format_args!("{topic}: {e}")),
        }
    }

    /// Subscribes every pass-through channel; dropping the result unsubscribes.
    pub async fn subscribe(self: &Arc<Self>, node: &Node) -> anyhow::Result<Vec<TypedSubscriber>> {
        let mut subs = Vec::new();
        for p in &self.channels {
            let raw = self.raw(p)?;
            let me = self.clone();
            let topic = p.topic.clone();
            let gate = self.gate();
            let sub = match p.source {
                Source::JointState => forward::<pb::JointState>(node, raw, |_| {}).await?,
                Source::Tactile(_) => forward::<pb::TactileFrame>(node, raw, |_| {}).await?,
                Source::Telemetry => {
                    forward::<pb::ControllerTelemetry>(node, raw, move |m| {
                        if me.wanted() && pass(&gate, None) {
                            me.emit(&me.tf, &topic, frames::fingertip_transforms(m));
                            me.emit(&me.scene, &topic, scene::fingertips(m));
                        }
                    })
                    .await?
                }
                Source::Object => {
                    forward::<pb::ObjectState>(node, raw, move |m| {
                        if me.wanted() && pass(&gate, None) {
                            let tf = frames::object_transform(m).map(|t| FrameTransforms {
                                transforms: vec![t],
                            });
                            me.emit(&me.tf, &topic, tf);
                            me.emit(&me.scene, &topic, scene::object(m));
                        }
                    })
                    .await?
                }
                Source::GraspPlan => {
                    forward::<pb::GraspPlan>(node, raw, move |m| {
                        // Plans are rare and each replaces the last: never throttled.
                        if me.wanted() {
                            me.emit(&me.scene, &topic, scene::plan(m));
                        }
                    })
                    .await?
                }
                Source::Contact(_) | Source::GroundTruthContact(_) => {
                    let gt = matches!(p.source, Source::GroundTruthContact(_));
                    forward::<pb::ContactFrame>(node, raw, move |m| {
                        if me.wanted() && pass(&gate, Some(m.status)) {
                            me.emit(&me.scene, &topic, scene::contact(m, gt));
                        }
                    })
                    .await?
                }
            };
            subs.push(sub);
        }
        Ok(subs)
    }

    /// Whether a Foxglove client subscribed to `/tf` or `/scene` (no mapping work otherwise).
    fn wanted(&self) -> bool {
        self.tf.has_sinks() || self.scene.has_sinks()
    }
}

/// Whether this event of a derived stream goes through its throttle (`state`: an event whose
/// state changed always goes).
fn pass(gate: &Gate, state: Option<i32>) -> bool {
    let now = Instant::now();
    gate.lock().is_ok_and(|mut g| match state {
        Some(s) => g.allow_or_changed(now, s),
        None => g.allow(now),
    })
}

/// Subscribes `M` on `raw`'s topic: every accepted message goes out on `raw` as protobuf,
/// then to `then`.
async fn forward<M: BusMessage>(
    node: &Node,
    raw: Arc<RawChannel>,
    then: impl Fn(&M) + Send + Sync + 'static,
) -> anyhow::Result<TypedSubscriber> {
    let key = raw.topic().to_string();
    Ok(node
        .subscribe::<M, _>(&key, move |m, _| {
            if raw.has_sinks() {
                raw.log(&m.encode_to_vec());
            }
            then(&m);
        })
        .await?)
}
