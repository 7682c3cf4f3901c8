//! `handsync-foxglove mcap`: a recording written the way `handsync record` writes it (topic =
//! zenoh key, schema `handsync.v1.<Type>` with the descriptor set, zstd chunks) comes back
//! byte for byte with `/tf` and `/scene` added; garbage and NaN are copied, never mapped.

use foxglove::messages::{FrameTransforms, SceneUpdate};
use handsync_bus::Keys;
use handsync_foxglove::mcap3d::{Mcap3dStats, add_scene};
use handsync_proto::v1 as pb;
use prost::Message as _;
use std::collections::BTreeMap;
use std::io::Cursor;

fn telemetry(y: f64) -> pb::ControllerTelemetry {
    pb::ControllerTelemetry {
        z_coupling: 0.3,
        fingers: vec![pb::FingerTelemetry {
            finger: pb::Finger::Index as i32,
            position: Some([0.01, y, 0.1].into()),
            ..Default::default()
        }],
        ..Default::default()
    }
}

/// A recording as `handsync record` makes one: (topic, type, payload) in order.
fn recording(messages: &[(String, &str, Vec<u8>)]) -> Vec<u8> {
    let mut w = mcap::WriteOptions::new()
        .profile("")
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let mut channels = BTreeMap::new();
    for (i, (topic, ty, payload)) in messages.iter().enumerate() {
        let id = *channels.entry(topic.clone()).or_insert_with(|| {
            let s = w
                .add_schema(ty, "protobuf", handsync_proto::FILE_DESCRIPTOR_SET)
                .unwrap();
            w.add_channel(s, topic, "protobuf", &BTreeMap::new())
                .unwrap()
        });
        let t = 1_000_000_000 + i as u64 * 1_000_000;
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: id,
                sequence: i as u32 + 1,
                log_time: t,
                publish_time: t,
            },
            payload,
        )
        .unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

#[test]
fn a_recording_gains_its_frames_and_scene_and_keeps_every_message() {
    let k = Keys::new("left").unwrap();
    let contact = pb::ContactFrame {
        finger: pb::Finger::Ring as i32,
        status: pb::ContactStatus::InContact as i32,
        point: Some([0.0, 0.05, 0.1].into()),
        normal: Some([0.0, 1.0, 0.0].into()),
        force: 1.0,
        ..Default::default()
    };
    let object = pb::ObjectState {
        name: "cuboid".into(),
        position: Some([0.0, 0.06, 0.09].into()),
        ..Default::default()
    };
    let joints = pb::JointState {
        position: vec![0.2; 16],
        velocity: vec![0.0; 16],
        ..Default::default()
    };
    let input = vec![
        (
            k.joints_state(),
            "handsync.v1.JointState",
            joints.encode_to_vec(),
        ),
        (
            k.controller_telemetry(),
            "handsync.v1.ControllerTelemetry",
            telemetry(0.05).encode_to_vec(),
        ),
        (
            k.controller_telemetry(),
            "handsync.v1.ControllerTelemetry",
            telemetry(f64::NAN).encode_to_vec(),
        ),
        (
            k.controller_telemetry(),
            "handsync.v1.ControllerTelemetry",
            b"\xff\xff junk".to_vec(),
        ),
        (
            k.debug_contact(pb::Finger::Ring),
            "handsync.v1.ContactFrame",
            contact.encode_to_vec(),
        ),
        (
            k.object_state(),
            "handsync.v1.ObjectState",
            object.encode_to_vec(),
        ),
    ];
    let (stats, out) = add_scene(&recording(&input), Cursor::new(Vec::new())).unwrap();
    assert_eq!(
        stats,
        Mcap3dStats {
            copied: 6,
            tf: 2,
            scene: 3,
            undecodable: 1,
            refused: 1,
        }
    );

    let bytes = out.into_inner();
    let mut copied = Vec::new();
    let mut tf = Vec::new();
    let mut scene = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        match m.channel.topic.as_str() {
            "/tf" => {
                assert_eq!(schema.name, "foxglove.FrameTransforms");
                tf.push((m.log_time, FrameTransforms::decode(&*m.data).unwrap()));
            }
            "/scene" => {
                assert_eq!(schema.name, "foxglove.SceneUpdate");
                scene.push(SceneUpdate::decode(&*m.data).unwrap());
            }
            topic => {
                assert_eq!(&*schema.data, handsync_proto::FILE_DESCRIPTOR_SET);
                copied.push((topic.to_string(), schema.name.clone(), m.data.to_vec()));
            }
        }
    }
    let want: Vec<_> = input
        .iter()
        .map(|(t, ty, p)| (t.clone(), ty.to_string(), p.clone()))
        .collect();
    assert_eq!(copied, want, "every message, in order, byte for byte");

    let (t0, first) = &tf[0];
    assert_eq!(*t0, 1_001_000_000, "at the telemetry's log time");
    let p = first.transforms[0].translation.unwrap();
    assert_eq!(first.transforms[0].child_frame_id, "fingertip_index");
    assert_eq!([p.x, p.y, p.z], [0.01, 0.05, 0.1]);
    assert_eq!(tf[1].1.transforms[0].child_frame_id, "object");
    let ids: Vec<&str> = scene
        .iter()
        .flat_map(|s| s.entities.iter().map(|e| e.id.as_str()))
        .collect();
    assert_eq!(ids, ["fingertips", "contact_gt/ring", "object"]);
}

#[test]
fn what_is_not_mcap_is_an_error() {
    assert!(add_scene(b"not an mcap file", Cursor::new(Vec::new())).is_err());
}

#[test]
fn the_mcap_command_writes_a_new_file_and_never_overwrites() {
    let dir = std::env::temp_dir().join(format!("handsync-foxglove-mcap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (input, output) = (dir.join("run.mcap"), dir.join("run-3d.mcap"));
    let _ = std::fs::remove_file(&output);
    let k = Keys::new("left").unwrap();
    std::fs::write(
        &input,
        recording(&[(
            k.controller_telemetry(),
            "handsync.v1.ControllerTelemetry",
            telemetry(0.05).encode_to_vec(),
        )]),
    )
    .unwrap();
    let run = || {
        std::process::Command::new(env!("CARGO_BIN_EXE_handsync-foxglove"))
            .arg("mcap")
            .arg(&input)
            .arg(&output)
            .output()
            .unwrap()
    };
    let first = run();
    assert!(first.status.success(), "{first:?}");
    let said = String::from_utf8_lossy(&first.stdout);
    assert!(
        said.contains("1 messages copied, 1 /tf and 1 /scene added"),
        "{said}"
    );
    let written = std::fs::read(&output).unwrap();
    let topics: Vec<String> = mcap::MessageStream::new(&written)
        .unwrap()
        .map(|m| m.unwrap().channel.topic.clone())
        .collect();
    assert_eq!(
        topics,
        [k.controller_telemetry(), "/tf".into(), "/scene".into()]
    );
    let again = run();
    assert!(!again.status.success(), "an existing output is refused");
    assert_eq!(
        std::fs::read(&output).unwrap(),
        written,
        "and left as it was"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
