//! Typed publish/subscribe between two isolated loopback sessions.

use handsync_bus::testing::{DEFAULT_WAIT, loopback_sessions, wait_until, within};
use handsync_bus::{Keys, Node, NodeOptions, Qos};
use handsync_proto::v1::{Finger, JointState, TactileFrame};
use std::time::Duration;

fn joint_state(v: f64) -> JointState {
    JointState {
        position: vec![v; 16],
        velocity: vec![0.0; 16],
        measured_torque: vec![0.0; 16],
        ..Default::default()
    }
}

async fn nodes() -> (Node, Node) {
    let (mut s, _) = loopback_sessions(2).await.expect("loopback sessions");
    let b = s.pop().unwrap();
    let a = s.pop().unwrap();
    let opts = NodeOptions {
        health_period: Duration::from_millis(100),
    };
    let na = Node::with_session(a, "left", "alpha", "a1", opts.clone())
        .await
        .unwrap();
    let nb = Node::with_session(b, "left", "beta", "b1", opts)
        .await
        .unwrap();
    (na, nb)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn typed_messages_arrive_stamped_and_in_order() {
    let (a, b) = nodes().await;
    let key = a.keys().joints_state();
    let (_sub, mut rx) = a.subscribe_channel::<JointState>(&key, 64).await.unwrap();
    let publisher = b.publisher::<JointState>(&key, Qos::Control).await.unwrap();
    wait_until(DEFAULT_WAIT, async || publisher.has_subscribers().await)
        .await
        .unwrap();
    for i in 0..10 {
        publisher.put(joint_state(i as f64)).await.unwrap();
    }
    for i in 0..10 {
        let (k, m) = within(DEFAULT_WAIT, rx.recv())
            .await
            .unwrap()
            .expect("message");
        assert_eq!(k, key);
        let h = m.header.expect("stamped header");
        assert_eq!(h.sequence, i + 1);
        assert_eq!(h.source, "beta/b1");
        assert!(h.stamp_ns > 0);
        assert_eq!(m.position[0], i as f64);
    }
    a.stop().await.unwrap();
    b.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn latest_slot_gets_the_newest_value() {
    let (a, b) = nodes().await;
    let key = a.keys().tactile_raw(Finger::Thumb);
    let (_sub, mut slot) = a
        .subscribe_latest::<TactileFrame, [f64; 19]>(&key, [0.0; 19], |m| {
            m.electrodes.as_slice().try_into().ok()
        })
        .await
        .unwrap();
    let publisher = b
        .publisher::<TactileFrame>(&key, Qos::Stream)
        .await
        .unwrap();
    wait_until(DEFAULT_WAIT, async || publisher.has_subscribers().await)
        .await
        .unwrap();
    for i in 1..=5 {
        let f = TactileFrame {
            finger: Finger::Thumb as i32,
            electrodes: vec![i as f64; 19],
            ..Default::default()
        };
        publisher.put(f).await.unwrap();
    }
    wait_until(DEFAULT_WAIT, async || slot.read().0[0] == 5.0)
        .await
        .expect("newest value reaches the slot");
    assert!(slot.writes() <= 5);
    a.stop().await.unwrap();
    b.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn liveliness_shows_nodes_and_their_departure() {
    let (a, b) = nodes().await;
    let keys = Keys::new("left").unwrap();
    let limit = Duration::from_millis(500);
    wait_until(DEFAULT_WAIT, async || {
        handsync_bus::alive_services(a.session(), &keys, limit)
            .await
            .unwrap()
            .contains(&("beta".into(), "b1".into()))
    })
    .await
    .expect("beta announces itself");
    b.stop().await.unwrap();
    wait_until(DEFAULT_WAIT, async || {
        !handsync_bus::alive_services(a.session(), &keys, limit)
            .await
            .unwrap()
            .iter()
            .any(|(s, _)| s == "beta")
    })
    .await
    .expect("beta's token disappears when it stops");
    a.stop().await.unwrap();
}
