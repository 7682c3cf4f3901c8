//! The real `handsync-foxglove` on an isolated loopback bus, watched by a WebSocket client
//! speaking Foxglove's protocol (subprotocol `foxglove.sdk.v1`, the one the `foxglove` crate's
//! server negotiates): it receives `serverInfo` and `advertise`, subscribes, and decodes the
//! binary message-data frames (opcode 0x01, u32 subscription id, u64 log time, payload) of
//! handsync's channels and of `/tf` and `/scene` while the test publishes on the bus, among
//! them a NaN telemetry and a payload that is not protobuf at all.

use base64::Engine as _;
use foxglove::messages::{FrameTransforms, SceneUpdate};
use futures::{SinkExt, StreamExt};
use handsync_bus::Keys;
use handsync_bus::testing::{ServiceProcess, free_port, listening_peer, within};
use handsync_proto::v1 as pb;
use prost::Message as _;
use std::collections::HashMap;
use std::time::Duration;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::protocol::Message as Ws;

const LIMIT: Duration = Duration::from_secs(30);

fn joints() -> pb::JointState {
    pb::JointState {
        position: (0..16).map(|i| i as f64 * 0.1).collect(),
        velocity: vec![0.0; 16],
        ..Default::default()
    }
}

fn telemetry(z_coupling: f64, index_y: f64) -> pb::ControllerTelemetry {
    let f = |finger: pb::Finger, p: [f64; 3]| pb::FingerTelemetry {
        finger: finger as i32,
        position: Some(p.into()),
        coupled: true,
        ..Default::default()
    };
    pb::ControllerTelemetry {
        z_coupling,
        fingers: vec![
            f(pb::Finger::Index, [0.01, index_y, 0.10]),
            f(pb::Finger::Middle, [0.0, 0.05, 0.11]),
            f(pb::Finger::Ring, [-0.01, 0.05, 0.10]),
            f(pb::Finger::Thumb, [0.03, -0.02, 0.06]),
        ],
        ..Default::default()
    }
}

fn contact() -> pb::ContactFrame {
    pb::ContactFrame {
        finger: pb::Finger::Index as i32,
        status: pb::ContactStatus::InContact as i32,
        point: Some([0.012, 0.05, 0.1].into()),
        normal: Some([0.0, 0.0, 1.0].into()),
        frame: "palm".into(),
        force: 2.5,
        ..Default::default()
    }
}

fn object() -> pb::ObjectState {
    pb::ObjectState {
        name: "cuboid".into(),
        position: Some([0.0, 0.06, 0.09].into()),
        orientation: Some(pb::Quat::IDENTITY),
        frame: "palm".into(),
        ..Default::default()
    }
}

/// What the client saw, by subscription.
#[derive(Default)]
struct Seen {
    joints: Option<pb::JointState>,
    telemetry: Vec<pb::ControllerTelemetry>,
    contact: Option<pb::ContactFrame>,
    object: Option<pb::ObjectState>,
    fingertip_tf: Option<[f64; 3]>,
    object_tf: Option<[f64; 3]>,
    tf_messages: usize,
    fingertips: Option<usize>,
    arrow_at: Option<[f64; 3]>,
    cube: Option<[f64; 3]>,
}

impl Seen {
    fn complete(&self) -> bool {
        self.joints.is_some()
            && self.telemetry.iter().any(|t| t.z_coupling == 0.7)
            && self
                .telemetry
                .iter()
                .any(|t| t.z_coupling == 0.111 && t.fingers[0].position.unwrap().y.is_nan())
            && self.contact.is_some()
            && self.object.is_some()
            && self.fingertip_tf.is_some()
            && self.object_tf.is_some()
            && self.fingertips.is_some()
            && self.arrow_at.is_some()
            && self.cube.is_some()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_foxglove_client_decodes_the_live_bus() {
    let (session, endpoint) = within(LIMIT, listening_peer()).await.unwrap().unwrap();
    let keys = Keys::new("left").unwrap();
    let ws_port = free_port().unwrap();
    let mut svc = ServiceProcess::spawn(
        ServiceProcess::command(env!("CARGO_BIN_EXE_handsync-foxglove")).args([
            "--hand",
            "left",
            "--connect",
            &endpoint,
            "--ws-listen",
            &format!("127.0.0.1:{ws_port}"),
            "--instance",
            "t1",
            "--scene-hz",
            "1000",
        ]),
    )
    .unwrap();
    svc.wait_alive(&session, &keys, "foxglove", "t1", LIMIT)
        .await
        .unwrap();

    let mut req = format!("ws://127.0.0.1:{ws_port}")
        .into_client_request()
        .unwrap();
    req.headers_mut().insert(
        "sec-websocket-protocol",
        HeaderValue::from_static("foxglove.sdk.v1"),
    );
    let (mut ws, resp) = within(LIMIT, tokio_tungstenite::connect_async(req))
        .await
        .unwrap()
        .unwrap();
    assert_eq!(
        resp.headers().get("sec-websocket-protocol").unwrap(),
        "foxglove.sdk.v1"
    );

    // serverInfo, then the advertisements of every channel (created before we connected).
    let want = [
        keys.joints_state(),
        keys.controller_telemetry(),
        keys.debug_contact(pb::Finger::Index),
        keys.object_state(),
        "/tf".to_string(),
        "/scene".to_string(),
    ];
    let mut server_info = false;
    let mut channels: HashMap<String, serde_json::Value> = HashMap::new();
    within(LIMIT, async {
        while !(server_info && want.iter().all(|t| channels.contains_key(t))) {
            let msg = ws.next().await.expect("socket open").expect("a frame");
            let Ws::Text(text) = msg else { continue };
            let v: serde_json::Value = serde_json::from_str(&text).unwrap();
            match v["op"].as_str() {
                Some("serverInfo") => {
                    assert_eq!(v["name"], "handsync left");
                    server_info = true;
                }
                Some("advertise") => {
                    for c in v["channels"].as_array().unwrap() {
                        channels.insert(c["topic"].as_str().unwrap().to_string(), c.clone());
                    }
                }
                _ => {}
            }
        }
    })
    .await
    .unwrap();
    let t = &channels[&keys.controller_telemetry()];
    assert_eq!(t["encoding"], "protobuf");
    assert_eq!(t["schemaName"], "handsync.v1.ControllerTelemetry");
    assert_eq!(t["schemaEncoding"], "protobuf");
    let fds = base64::engine::general_purpose::STANDARD
        .decode(t["schema"].as_str().unwrap())
        .unwrap();
    assert_eq!(fds, handsync_proto::FILE_DESCRIPTOR_SET);
    assert_eq!(channels["/tf"]["schemaName"], "foxglove.FrameTransforms");
    assert_eq!(channels["/scene"]["schemaName"], "foxglove.SceneUpdate");
    assert_eq!(
        channels[&keys.debug_contact(pb::Finger::Index)]["schemaName"],
        "handsync.v1.ContactFrame"
    );

    // Subscription id i + 1 for want[i].
    let subs: Vec<serde_json::Value> = want
        .iter()
        .enumerate()
        .map(|(i, t)| serde_json::json!({"id": i + 1, "channelId": channels[t]["id"]}))
        .collect();
    let subscribe = serde_json::json!({"op": "subscribe", "subscriptions": subs});
    within(LIMIT, ws.send(Ws::Text(subscribe.to_string().into())))
        .await
        .unwrap()
        .unwrap();

    // Publish until everything was seen (the subscription reaches the server asynchronously).
    let mut seen = Seen::default();
    let mut tick = tokio::time::interval(Duration::from_millis(25));
    let put = async |key: String, bytes: Vec<u8>| {
        within(LIMIT, async { session.put(key, bytes).await })
            .await
            .unwrap()
            .unwrap();
    };
    let r = within(LIMIT, async {
        while !seen.complete() {
            tokio::select! {
                _ = tick.tick() => {
                    put(keys.joints_state(), joints().encode_to_vec()).await;
                    put(keys.controller_telemetry(), b"\xff\xff not protobuf".to_vec()).await;
                    put(keys.controller_telemetry(), telemetry(0.111, f64::NAN).encode_to_vec()).await;
                    put(keys.controller_telemetry(), telemetry(0.7, 0.05).encode_to_vec()).await;
                    put(keys.debug_contact(pb::Finger::Index), contact().encode_to_vec()).await;
                    put(keys.object_state(), object().encode_to_vec()).await;
                }
                msg = ws.next() => {
                    let msg = msg.expect("socket open").expect("a frame");
                    if let Ws::Binary(b) = msg {
                        on_data(&b, &mut seen);
                    }
                }
            }
        }
    })
    .await;
    assert!(
        r.is_ok(),
        "not everything arrived within {LIMIT:?}: joints {} telemetry {} contact {} object {} tf {:?}/{:?} scene {:?}/{:?}/{:?}",
        seen.joints.is_some(),
        seen.telemetry.len(),
        seen.contact.is_some(),
        seen.object.is_some(),
        seen.fingertip_tf,
        seen.object_tf,
        seen.fingertips,
        seen.arrow_at,
        seen.cube
    );
    assert!(
        svc.exited().unwrap().is_none(),
        "garbage and NaN did not stop it"
    );

    let j = seen.joints.as_ref().unwrap();
    assert_eq!(j.position[5], 0.5);
    let good = seen.telemetry.iter().find(|t| t.z_coupling == 0.7).unwrap();
    assert_eq!(good.fingers[3].position.unwrap().z, 0.06);
    let c = seen.contact.as_ref().unwrap();
    assert_eq!((c.force, c.normal.unwrap().z), (2.5, 1.0));
    assert_eq!(seen.object.as_ref().unwrap().name, "cuboid");
    assert_eq!(seen.fingertip_tf, Some([0.01, 0.05, 0.10]));
    assert_eq!(seen.object_tf, Some([0.0, 0.06, 0.09]));
    assert_eq!(seen.fingertips, Some(4));
    assert_eq!(seen.arrow_at, Some([0.012, 0.05, 0.1]));
    assert_eq!(seen.cube, Some([0.05, 0.05, 0.09]));
    eprintln!(
        "decoded: joints.position[5]={} | telemetry z_c={} ({} telemetry messages, NaN ones passed through) \
         | debug/contact/index force={} n=({},{},{}) | object {} | /tf ({} messages, every translation finite) \
         fingertip_index={:?} object={:?} | /scene fingertips={} spheres, contact_gt/index arrow at {:?}, object cube {:?}",
        j.position[5],
        good.z_coupling,
        seen.telemetry.len(),
        c.force,
        c.normal.unwrap().x,
        c.normal.unwrap().y,
        c.normal.unwrap().z,
        seen.object.as_ref().unwrap().name,
        seen.tf_messages,
        seen.fingertip_tf.unwrap(),
        seen.object_tf.unwrap(),
        seen.fingertips.unwrap(),
        seen.arrow_at.unwrap(),
        seen.cube.unwrap()
    );
    // A clean close: the server sees the client leave, not a reset.
    let _ = within(LIMIT, ws.close(None)).await;
    let status = svc.terminate(LIMIT).await.unwrap();
    assert!(status.success(), "{status}");
}

fn xyz(v: Option<foxglove::messages::Vector3>) -> [f64; 3] {
    let v = v.expect("a vector");
    [v.x, v.y, v.z]
}

/// Decodes one message-data frame into `seen`; panics on anything malformed.
fn on_data(b: &[u8], seen: &mut Seen) {
    assert_eq!(b[0], 0x01, "message data opcode");
    let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
    let log_time = u64::from_le_bytes(b[5..13].try_into().unwrap());
    assert!(log_time > 0);
    let payload = &b[13..];
    match sub {
        1 => seen.joints = Some(pb::JointState::decode(payload).unwrap()),
        2 => seen
            .telemetry
            .push(pb::ControllerTelemetry::decode(payload).unwrap()),
        3 => seen.contact = Some(pb::ContactFrame::decode(payload).unwrap()),
        4 => seen.object = Some(pb::ObjectState::decode(payload).unwrap()),
        5 => {
            let tf = FrameTransforms::decode(payload).unwrap();
            seen.tf_messages += 1;
            for t in tf.transforms {
                let p = xyz(t.translation);
                assert!(p.iter().all(|v| v.is_finite()), "a NaN reached /tf: {t:?}");
                assert_eq!(t.parent_frame_id, "palm");
                match t.child_frame_id.as_str() {
                    "fingertip_index" => seen.fingertip_tf = Some(p),
                    "object" => seen.object_tf = Some(p),
                    _ => {}
                }
            }
        }
        6 => {
            let up = SceneUpdate::decode(payload).unwrap();
            for e in up.entities {
                match e.id.as_str() {
                    "fingertips" => seen.fingertips = Some(e.spheres.len()),
                    "contact_gt/index" => {
                        seen.arrow_at = Some(xyz(e.arrows[0].pose.unwrap().position))
                    }
                    "object" => seen.cube = Some(xyz(e.cubes[0].size)),
                    _ => {}
                }
            }
        }
        other => panic!("a frame for subscription {other}, never made"),
    }
}
