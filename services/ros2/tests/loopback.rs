//! The real `handsync-ros2` on an isolated loopback bus, with the test playing
//! zenoh-plugin-ros2dds: it puts CDR `sensor_msgs/msg/JointState` payloads on the key the
//! bridge routes `/joint_states` to and reads the CDR `std_msgs/msg/Float64MultiArray` the
//! service puts on the key of `/<controller>/commands`; on the handsync side it reads
//! `joints/state` and publishes `joints/command`.

use handsync_bus::Keys;
use handsync_bus::testing::{ServiceProcess, listening_peer, within};
use handsync_proto::v1 as pb;
use handsync_ros2::msgs::{
    Float64MultiArray, Header, JointState, RosMessage as _, TfMessage, Time, WrenchStamped,
};
use handsync_ros2::{FingerOrder, JointMap};
use prost::Message as _;
use std::time::Duration;

const LIMIT: Duration = Duration::from_secs(30);

struct Setup<'a> {
    args: &'a [&'a str],
    /// The torque limit the service must clamp to (|τ| ≤ it, every joint).
    limit: f64,
    map: JointMap,
    state_key: &'a str,
    command_key: &'a str,
}

/// A ROS JointState listing the joints in a shuffled order, each joint's value `i * 0.01`
/// (position), `i + 0.5` (velocity), `-i` (effort) for handsync index `i`.
fn shuffled_state(map: &JointMap) -> JointState {
    let order = [5, 12, 0, 9, 15, 3, 7, 1, 14, 10, 2, 13, 8, 6, 11, 4];
    JointState {
        header: Header {
            stamp: Time {
                sec: 1_700_000_000,
                nanosec: 5,
            },
            frame_id: String::new(),
        },
        name: order
            .iter()
            .map(|&i| map.ros_name(i).unwrap().to_string())
            .collect(),
        position: order.iter().map(|&i| i as f64 * 0.01).collect(),
        velocity: order.iter().map(|&i| i as f64 + 0.5).collect(),
        effort: order.iter().map(|&i| -(i as f64)).collect(),
    }
}

/// The service for hand `left`, instance `t`, with `args`, alive on a fresh loopback bus.
async fn start(args: &[&str]) -> (zenoh::Session, Keys, ServiceProcess) {
    let (session, endpoint) = listening_peer().await.unwrap();
    let keys = Keys::new("left").unwrap();
    let mut cmd = ServiceProcess::command(env!("CARGO_BIN_EXE_handsync-ros2"));
    cmd.args(["--connect", &endpoint, "--hand", "left", "--instance", "t"])
        .args(args);
    let mut svc = ServiceProcess::spawn(&mut cmd).unwrap();
    svc.wait_alive(&session, &keys, "ros2", "t", LIMIT)
        .await
        .unwrap();
    (session, keys, svc)
}

/// Publishes `payload` on `key` every 100 ms until `sub` receives a sample; its payload.
async fn put_until_received(
    session: &zenoh::Session,
    key: &str,
    payload: Vec<u8>,
    sub: &zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
) -> Vec<u8> {
    within(LIMIT, async {
        loop {
            session.put(key, payload.clone()).await.unwrap();
            if let Ok(Ok(s)) = within(Duration::from_millis(100), sub.recv_async()).await {
                break s.payload().to_bytes().to_vec();
            }
        }
    })
    .await
    .unwrap()
}

async fn run(setup: Setup<'_>, check_watchdog: bool) {
    let (session, keys, mut svc) = start(setup.args).await;

    // ROS → handsync.
    let states = session
        .declare_subscriber(keys.joints_state())
        .await
        .unwrap();
    let ros_state = shuffled_state(&setup.map).to_cdr();
    let state = within(LIMIT, async {
        loop {
            // Garbage first: refused, and the service goes on.
            session
                .put(setup.state_key, vec![0x00, 0x01, 0x00, 0x00, 0xff])
                .await
                .unwrap();
            session
                .put(setup.state_key, ros_state.clone())
                .await
                .unwrap();
            if let Ok(Ok(s)) = within(Duration::from_millis(200), states.recv_async()).await {
                break pb::JointState::decode(&*s.payload().to_bytes()).unwrap();
            }
        }
    })
    .await
    .unwrap();
    let want = |f: fn(f64) -> f64| (0..16).map(|i| f(i as f64)).collect::<Vec<_>>();
    assert_eq!(state.position, want(|i| i * 0.01));
    assert_eq!(state.velocity, want(|i| i + 0.5));
    assert_eq!(state.measured_torque, want(|i| -i));
    let h = state.header.unwrap();
    assert_eq!(h.stamp_ns, 1_700_000_000_000_000_005);
    assert!(h.sequence >= 1);
    assert_eq!(h.source, "ros2/t");

    // handsync → ROS.
    let commands = session.declare_subscriber(setup.command_key).await.unwrap();
    // -0.75 … 0.75: the ends lie beyond the hand's ±0.7 N·m (and more beyond a tighter
    // --max-torque); the service clamps them.
    let torque: Vec<f64> = (0..16).map(|i| 0.1 * i as f64 - 0.75).collect();
    let command = pb::TorqueCommand {
        torque: torque.clone(),
        mode: pb::ControlMode::Active as i32,
        ..Default::default()
    }
    .encode_to_vec();
    let out = within(LIMIT, async {
        loop {
            session
                .put(keys.joints_command(), command.clone())
                .await
                .unwrap();
            if let Ok(Ok(s)) = within(Duration::from_millis(50), commands.recv_async()).await {
                break Float64MultiArray::from_cdr(&s.payload().to_bytes()).unwrap();
            }
        }
    })
    .await
    .unwrap();
    // In the controller's joint order: controller joint k carries handsync joint command[k].
    let expected: Vec<f64> = setup
        .map
        .command_joints()
        .iter()
        .map(|n| torque[setup.map.index_of(n).unwrap()].clamp(-setup.limit, setup.limit))
        .collect();
    assert_eq!(out.data, expected);
    assert_ne!(out.data, torque, "the order was not changed at all");

    if check_watchdog {
        // No more commands: within the timeout (300 ms) plus slack, zero torque goes out.
        let zero = within(Duration::from_secs(5), async {
            loop {
                let s = commands.recv_async().await.unwrap();
                let m = Float64MultiArray::from_cdr(&s.payload().to_bytes()).unwrap();
                if m.data.iter().all(|&x| x == 0.0) {
                    break m;
                }
            }
        })
        .await
        .unwrap();
        assert_eq!(zero.data.len(), 16);
    }

    assert!(svc.exited().unwrap().is_none(), "the service died");
    let status = svc.terminate(Duration::from_secs(10)).await.unwrap();
    assert!(status.success(), "exit status {status}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn defaults_map_joint_states_and_commands_and_zero_a_stale_command() {
    run(
        Setup {
            args: &["--command-timeout-ms", "300"],
            limit: 0.7,
            map: JointMap::new("", FingerOrder::ThumbFirst).unwrap(),
            state_key: "joint_states",
            command_key: "allegro_hand_effort_controller/commands",
        },
        true,
    )
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn prefix_namespace_controller_finger_order_and_joint_order_options() {
    // index-first numbering sorts into handsync's own order; the controller here lists its
    // joints in reverse (`--command-joints`), so the command order still changes.
    let map = JointMap::new("ah_", FingerOrder::IndexFirst).unwrap();
    let reversed: Vec<String> = (0..16)
        .rev()
        .map(|i| map.ros_name(i).unwrap().to_string())
        .collect();
    let joints = reversed.join(",");
    run(
        Setup {
            args: &[
                "--joint-prefix",
                "ah_",
                "--finger-order",
                "index-first",
                "--ros-namespace",
                "/bot1",
                "--controller-name",
                "my_effort_controller",
                "--command-timeout-ms",
                "0",
                "--command-joints",
                &joints,
                "--max-torque",
                "0.25",
            ],
            limit: 0.25,
            map: map.clone().with_command_joints(&reversed).unwrap(),
            state_key: "bot1/joint_states",
            command_key: "bot1/my_effort_controller/commands",
        },
        false,
    )
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn contacts_object_and_fingertips_go_out_as_wrench_and_tf() {
    let (session, keys, mut svc) = start(&["--command-timeout-ms", "0"]).await;
    let wrench = session
        .declare_subscriber("handsync_ros2/left/contact/index/wrench")
        .await
        .unwrap();
    let tf = session.declare_subscriber("tf").await.unwrap();

    let contact = pb::ContactFrame {
        finger: pb::Finger::Index as i32,
        status: pb::ContactStatus::InContact as i32,
        point: Some([0.01, 0.05, 0.1].into()),
        normal: Some([0.0, 0.6, 0.8].into()),
        frame: "palm".into(),
        force: 2.5,
        ..Default::default()
    };
    let w = put_until_received(
        &session,
        &keys.contact(pb::Finger::Index),
        contact.encode_to_vec(),
        &wrench,
    )
    .await;
    let w = WrenchStamped::from_cdr(&w).unwrap();
    assert_eq!(w.header.frame_id, "palm");
    assert!(
        (w.force.y - 1.5).abs() < 1e-12 && (w.force.z - 2.0).abs() < 1e-12,
        "{w:?}"
    );
    assert_eq!(w.force.x, 0.0);

    // The object: wait for its transform among the contact ones on /tf.
    let object = pb::ObjectState {
        name: "cuboid".into(),
        position: Some([0.0, 0.06, 0.09].into()),
        orientation: Some(pb::Quat::IDENTITY),
        frame: "palm".into(),
        ..Default::default()
    }
    .encode_to_vec();
    let t = within(LIMIT, async {
        loop {
            session
                .put(keys.object_state(), object.clone())
                .await
                .unwrap();
            if let Ok(Ok(s)) = within(Duration::from_millis(100), tf.recv_async()).await {
                let m = TfMessage::from_cdr(&s.payload().to_bytes()).unwrap();
                if let Some(t) = m
                    .transforms
                    .into_iter()
                    .find(|t| t.child_frame_id == "object")
                {
                    break t;
                }
            }
        }
    })
    .await
    .unwrap();
    assert_eq!(t.header.frame_id, "palm");
    assert_eq!(
        [t.translation.x, t.translation.y, t.translation.z],
        [0.0, 0.06, 0.09]
    );
    assert_eq!(t.rotation.w, 1.0);

    assert!(svc.exited().unwrap().is_none(), "the service died");
    assert!(
        svc.terminate(Duration::from_secs(10))
            .await
            .unwrap()
            .success()
    );
}
