//! The channels `handsync-foxglove` serves: topic, schema, and where on the bus it comes from.
//!
//! Pass-through channels carry handsync's messages as they travelled (protobuf), topic = the
//! zenoh key, schema = the message's full name with the compiled `FileDescriptorSet`
//! ([`handsync_proto::FILE_DESCRIPTOR_SET`]): exactly what `handsync record` writes into an
//! MCAP file, so a layout's topics and message paths hold for both. The derived channels
//! ([`TF_TOPIC`], [`SCENE_TOPIC`]) exist live only.

use handsync_bus::{BusMessage, FINGERS, Keys};
use handsync_proto::v1 as pb;

/// Topic of the frames ([`foxglove::messages::FrameTransforms`]).
pub const TF_TOPIC: &str = "/tf";
/// Topic of the 3-D scene ([`foxglove::messages::SceneUpdate`]).
pub const SCENE_TOPIC: &str = "/scene";
/// Message encoding and schema encoding of every handsync channel.
pub const PROTOBUF: &str = "protobuf";

/// What a pass-through channel carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// [`pb::JointState`].
    JointState,
    /// [`pb::ControllerTelemetry`] (also feeds `/tf` and `/scene`).
    Telemetry,
    /// [`pb::GraspPlan`] (also feeds `/scene`).
    GraspPlan,
    /// [`pb::ObjectState`] (also feeds `/tf` and `/scene`).
    Object,
    /// An estimated [`pb::ContactFrame`] of this finger (also feeds `/scene`).
    Contact(pb::Finger),
    /// The sim's ground-truth [`pb::ContactFrame`] of this finger (also feeds `/scene`).
    GroundTruthContact(pb::Finger),
    /// A raw [`pb::TactileFrame`] of this finger.
    Tactile(pb::Finger),
}

impl Source {
    /// The protobuf type carried, e.g. `handsync.v1.JointState`.
    pub fn type_name(self) -> &'static str {
        match self {
            Source::JointState => pb::JointState::TYPE_NAME,
            Source::Telemetry => pb::ControllerTelemetry::TYPE_NAME,
            Source::GraspPlan => pb::GraspPlan::TYPE_NAME,
            Source::Object => pb::ObjectState::TYPE_NAME,
            Source::Contact(_) | Source::GroundTruthContact(_) => pb::ContactFrame::TYPE_NAME,
            Source::Tactile(_) => pb::TactileFrame::TYPE_NAME,
        }
    }
}

/// One pass-through channel: a zenoh key served as the Foxglove topic of the same name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Passthrough {
    /// Topic and zenoh key, e.g. `handsync/left/joints/state`.
    pub topic: String,
    /// What it carries.
    pub source: Source,
}

/// Every pass-through channel of one hand: joint state, controller telemetry, grasp plan,
/// object state, then per finger (ff, mf, rf, th) the estimated contact, the sim's
/// ground-truth contact and the raw tactile frame.
pub fn passthrough(keys: &Keys) -> Vec<Passthrough> {
    let mut out = vec![
        Passthrough {
            topic: keys.joints_state(),
            source: Source::JointState,
        },
        Passthrough {
            topic: keys.controller_telemetry(),
            source: Source::Telemetry,
        },
        Passthrough {
            topic: keys.grasp_plan(),
            source: Source::GraspPlan,
        },
        Passthrough {
            topic: keys.object_state(),
            source: Source::Object,
        },
    ];
    for f in FINGERS {
        out.push(Passthrough {
            topic: keys.contact(f),
            source: Source::Contact(f),
        });
        out.push(Passthrough {
            topic: keys.debug_contact(f),
            source: Source::GroundTruthContact(f),
        });
        out.push(Passthrough {
            topic: keys.tactile_raw(f),
            source: Source::Tactile(f),
        });
    }
    out
}

/// The Foxglove schema of a handsync protobuf type: its full name, encoding `protobuf`, the
/// compiled `FileDescriptorSet` (the same record `handsync record` writes).
pub fn protobuf_schema(type_name: &str) -> foxglove::Schema {
    foxglove::Schema::new(type_name, PROTOBUF, handsync_proto::FILE_DESCRIPTOR_SET)
}
