//! Garbage and invalid payloads on a subscribed key are counted in health and dropped; the
//! subscriber keeps working.

use handsync_bus::testing::{DEFAULT_WAIT, loopback_sessions, wait_until, within};
use handsync_bus::{Node, NodeOptions, Qos, decode_health};
use handsync_proto::v1::{Health, JointState};
use prost::Message;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn garbage_is_counted_in_health_and_dropped() {
    let (mut s, _) = loopback_sessions(3).await.unwrap();
    let observer = s.pop().unwrap();
    let b = s.pop().unwrap();
    let a = s.pop().unwrap();
    let opts = NodeOptions {
        health_period: Duration::from_millis(100),
    };
    let ctrl = Node::with_session(a, "left", "controller", "c1", opts.clone())
        .await
        .unwrap();
    let noisy = Node::with_session(b, "left", "noisy", "n1", opts)
        .await
        .unwrap();

    let key = ctrl.keys().joints_state();
    let accepted = Arc::new(AtomicU64::new(0));
    let acc = accepted.clone();
    let _sub = ctrl
        .subscribe::<JointState, _>(&key, move |_m, _k| {
            acc.fetch_add(1, Ordering::Relaxed);
        })
        .await
        .unwrap();

    let (health_tx, mut health_rx) = tokio::sync::mpsc::channel::<Health>(64);
    let _health_sub = observer
        .declare_subscriber(ctrl.keys().health("controller", "c1").unwrap())
        .callback(move |s| {
            if let Ok(h) = decode_health(&s.payload().to_bytes()) {
                let _ = health_tx.try_send(h);
            }
        })
        .await
        .unwrap();

    let p = noisy
        .publisher::<JointState>(&key, Qos::Reliable)
        .await
        .unwrap();
    wait_until(DEFAULT_WAIT, async || p.has_subscribers().await)
        .await
        .unwrap();
    // 3 undecodable payloads, 2 that decode but are invalid (NaN, wrong size), 1 good one.
    for garbage in [
        vec![0xff, 0xff, 0xff, 0xff],
        vec![0x0a, 0x80],
        b"\x12\x07not a float".to_vec(),
    ] {
        p.put_raw(garbage).await.unwrap();
    }
    let mut nan = JointState {
        position: vec![0.0; 16],
        velocity: vec![0.0; 16],
        ..Default::default()
    };
    nan.position[4] = f64::NAN;
    p.put(nan).await.unwrap();
    p.put(JointState {
        position: vec![0.0; 3],
        velocity: vec![0.0; 16],
        ..Default::default()
    })
    .await
    .unwrap();
    p.put(JointState {
        position: vec![0.1; 16],
        velocity: vec![0.0; 16],
        ..Default::default()
    })
    .await
    .unwrap();

    let counters = within(DEFAULT_WAIT, async {
        loop {
            let h = health_rx.recv().await.expect("health stream");
            if let Some(c) = h.counters.iter().find(|c| c.key == key)
                && c.received == 6
            {
                return c.clone();
            }
        }
    })
    .await
    .expect("health reports the six samples");
    assert_eq!(counters.decode_errors, 3);
    assert_eq!(counters.invalid, 2);
    assert_eq!(accepted.load(Ordering::Relaxed), 1);
    assert_eq!(ctrl.stats().total_dropped(), 5);

    // Still subscribed and working after the burst.
    p.put(JointState {
        position: vec![0.2; 16],
        velocity: vec![0.0; 16],
        ..Default::default()
    })
    .await
    .unwrap();
    wait_until(DEFAULT_WAIT, async || accepted.load(Ordering::Relaxed) == 2)
        .await
        .unwrap();
    let _ = JointState::default().encode_to_vec();
    ctrl.stop().await.unwrap();
    noisy.stop().await.unwrap();
}
