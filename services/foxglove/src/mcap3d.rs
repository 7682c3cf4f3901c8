//! The 3-D scene for a recording: copies an MCAP file from `handsync record` and adds the
//! `/tf` and `/scene` messages the live service would have served, so the same layout's 3-D
//! panel works on a file too (`handsync-foxglove mcap IN OUT`).
//!
//! Every message of the input is written unchanged (topic, schema, times, sequence, bytes).
//! Each controller telemetry, object state, grasp plan and contact (classified by its topic,
//! as `handsync record` names it: [`handsync_bus::message_type_of`]) is followed by its
//! mapping ([`crate::frames`], [`crate::scene`]) at the same log and publish time, unthrottled.
//! A payload that does not decode, or a message the mapping refuses, is copied and counted,
//! never mapped.

use crate::channels::{PROTOBUF, SCENE_TOPIC, TF_TOPIC};
use crate::{frames, scene};
use foxglove::messages::{FrameTransforms, SceneUpdate};
use handsync_proto::v1 as pb;
use prost::Message as _;
use std::collections::{BTreeMap, HashMap};
use std::io::{Seek, Write};

/// Why a recording could not be converted.
#[derive(Debug, thiserror::Error)]
pub enum Mcap3dError {
    /// The input is not a readable MCAP file, or the output could not be written.
    #[error("MCAP: {0}")]
    Mcap(#[from] mcap::McapError),
    /// The Foxglove SDK has no schema for one of its own messages (never expected).
    #[error("the Foxglove SDK gave no schema for {0}")]
    NoSchema(&'static str),
}

/// What a conversion did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Mcap3dStats {
    /// Messages copied from the input.
    pub copied: u64,
    /// `/tf` messages added.
    pub tf: u64,
    /// `/scene` messages added.
    pub scene: u64,
    /// Messages of a mapped type whose payload did not decode.
    pub undecodable: u64,
    /// Decoded messages the mapping refused (NaN, missing field, unknown finger).
    pub refused: u64,
}

/// What one input message adds.
enum Derived {
    Tf(FrameTransforms),
    Scene(SceneUpdate),
}

fn derive(topic: &str, data: &[u8], stats: &mut Mcap3dStats) -> Vec<Derived> {
    let Some(ty) = handsync_bus::message_type_of(topic) else {
        return Vec::new();
    };
    let ground_truth = topic.contains("/debug/contact/");
    let mapped: Result<Vec<Derived>, ()> =
        match ty {
            "handsync.v1.ControllerTelemetry" => pb::ControllerTelemetry::decode(data)
                .map_err(|_| ())
                .map(|m| {
                    let tf = frames::fingertip_transforms(&m);
                    let sc = scene::fingertips(&m);
                    match (tf, sc) {
                        (Ok(t), Ok(s)) => vec![Derived::Tf(t), Derived::Scene(s)],
                        _ => {
                            stats.refused += 1;
                            Vec::new()
                        }
                    }
                }),
            "handsync.v1.ObjectState" => pb::ObjectState::decode(data).map_err(|_| ()).map(|m| {
                match (frames::object_transform(&m), scene::object(&m)) {
                    (Ok(t), Ok(s)) => vec![
                        Derived::Tf(FrameTransforms {
                            transforms: vec![t],
                        }),
                        Derived::Scene(s),
                    ],
                    _ => {
                        stats.refused += 1;
                        Vec::new()
                    }
                }
            }),
            "handsync.v1.GraspPlan" => pb::GraspPlan::decode(data).map_err(|_| ()).map(|m| {
                scene::plan(&m).map_or_else(
                    |_| {
                        stats.refused += 1;
                        Vec::new()
                    },
                    |s| vec![Derived::Scene(s)],
                )
            }),
            "handsync.v1.ContactFrame" => pb::ContactFrame::decode(data).map_err(|_| ()).map(|m| {
                scene::contact(&m, ground_truth).map_or_else(
                    |_| {
                        stats.refused += 1;
                        Vec::new()
                    },
                    |s| vec![Derived::Scene(s)],
                )
            }),
            _ => return Vec::new(),
        };
    mapped.unwrap_or_else(|()| {
        stats.undecodable += 1;
        Vec::new()
    })
}

fn foxglove_channel<T: foxglove::Encode, W: Write + Seek>(
    w: &mut mcap::Writer<W>,
    topic: &str,
    name: &'static str,
) -> Result<u16, Mcap3dError> {
    let s = T::get_schema().ok_or(Mcap3dError::NoSchema(name))?;
    let schema = w.add_schema(&s.name, &s.encoding, &s.data)?;
    Ok(w.add_channel(schema, topic, PROTOBUF, &BTreeMap::new())?)
}

/// Copies the MCAP file `input` into `out` with `/tf` and `/scene` added; returns what it did
/// and the finished writer's output.
pub fn add_scene<W: Write + Seek>(input: &[u8], out: W) -> Result<(Mcap3dStats, W), Mcap3dError> {
    let mut w = mcap::WriteOptions::new()
        .profile("")
        .library(concat!("handsync-foxglove ", env!("CARGO_PKG_VERSION")))
        .create(out)?;
    let tf = foxglove_channel::<FrameTransforms, _>(&mut w, TF_TOPIC, "foxglove.FrameTransforms")?;
    let sc = foxglove_channel::<SceneUpdate, _>(&mut w, SCENE_TOPIC, "foxglove.SceneUpdate")?;
    let mut channels: HashMap<u16, u16> = HashMap::new();
    let mut schemas: HashMap<u16, u16> = HashMap::new();
    let mut stats = Mcap3dStats::default();
    for m in mcap::MessageStream::new(input)? {
        let m = m?;
        let c = &m.channel;
        let id = match channels.get(&c.id) {
            Some(id) => *id,
            None => {
                let schema = match &c.schema {
                    Some(s) => match schemas.get(&s.id) {
                        Some(id) => *id,
                        None => {
                            let id = w.add_schema(&s.name, &s.encoding, &s.data)?;
                            schemas.insert(s.id, id);
                            id
                        }
                    },
                    None => 0,
                };
                let id = w.add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)?;
                channels.insert(c.id, id);
                id
            }
        };
        let header = |channel_id, sequence| mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        w.write_to_known_channel(&header(id, m.sequence), &m.data)?;
        stats.copied += 1;
        for d in derive(&c.topic, &m.data, &mut stats) {
            match d {
                Derived::Tf(t) => {
                    w.write_to_known_channel(&header(tf, 0), &t.encode_to_vec())?;
                    stats.tf += 1;
                }
                Derived::Scene(s) => {
                    w.write_to_known_channel(&header(sc, 0), &s.encode_to_vec())?;
                    stats.scene += 1;
                }
            }
        }
    }
    w.finish()?;
    Ok((stats, w.into_inner()))
}
