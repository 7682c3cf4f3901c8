//! The configured maximum message size (issue 17, item 3): a session drops a message larger
//! than its `max_message_size` (zenoh's defragmentation limit) and goes on receiving the
//! ones that fit; the default is 32 MiB, not zenoh's 1 GiB.

use handsync_bus::testing::{DEFAULT_WAIT, free_port, within};
use handsync_bus::{BusConfig, BusLayer, DEFAULT_MAX_MESSAGE_SIZE, Mode};
use std::time::Duration;

fn config(listen: &[String], connect: &[String], max: Option<usize>) -> zenoh::Config {
    let cfg = BusConfig::from_layers(
        BusLayer::default(),
        BusLayer::default(),
        BusLayer {
            mode: Some(Mode::Peer),
            connect: Some(connect.to_vec()),
            listen: Some(listen.to_vec()),
            multicast_scouting: Some(false),
            max_message_size: max,
            ..Default::default()
        },
    )
    .unwrap();
    let mut z = cfg.to_zenoh().unwrap();
    z.insert_json5("scouting/gossip/enabled", "false").unwrap();
    z
}

#[test]
fn the_default_is_32_mib_and_bad_sizes_are_errors() {
    let z = config(&[], &[], None);
    assert_eq!(
        z.get_json("transport/link/rx/max_message_size").unwrap(),
        DEFAULT_MAX_MESSAGE_SIZE.to_string()
    );
    let z = config(&[], &[], Some(1 << 20));
    assert_eq!(
        z.get_json("transport/link/rx/max_message_size").unwrap(),
        (1 << 20).to_string()
    );
    for bad in [0, 1000, (1 << 30) + 1] {
        let cfg = BusConfig::from_layers(
            BusLayer::default(),
            BusLayer::default(),
            BusLayer {
                max_message_size: Some(bad),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(cfg.to_zenoh().is_err(), "{bad} bytes accepted");
    }
    let env = BusLayer::from_env_with(|k| {
        (k == "HANDSYNC_ZENOH_MAX_MESSAGE_SIZE").then(|| "2097152".into())
    })
    .unwrap();
    assert_eq!(env.max_message_size, Some(2 << 20));
    assert!(
        BusLayer::from_env_with(|k| (k == "HANDSYNC_ZENOH_MAX_MESSAGE_SIZE").then(|| "2M".into()))
            .is_err()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_message_above_the_limit_is_dropped_and_the_next_one_arrives() {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let receiver = zenoh::open(config(std::slice::from_ref(&endpoint), &[], Some(1 << 20)))
        .await
        .unwrap();
    let sender = zenoh::open(config(&[], std::slice::from_ref(&endpoint), None))
        .await
        .unwrap();
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<usize>();
    let _sub = receiver
        .declare_subscriber("handsync/left/limits/test")
        .callback(move |s| {
            let _ = tx.send(s.payload().len());
        })
        .await
        .unwrap();
    // Blocking congestion control: on a loaded machine a dropping publisher could lose the
    // small messages behind the large one, which is not what this test is about.
    let publisher = sender
        .declare_publisher("handsync/left/limits/test")
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .await
        .unwrap();
    within(DEFAULT_WAIT, async {
        while !publisher.matching_status().await.unwrap().matching() {
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    })
    .await
    .expect("the receiver is seen");
    // 2 MiB (above the receiver's 1 MiB), then 512 KiB, then 10 bytes.
    for n in [2 << 20, 512 << 10, 10] {
        publisher.put(vec![7u8; n]).await.unwrap();
    }
    let mut got = Vec::new();
    within(Duration::from_secs(20), async {
        while got.len() < 2 {
            got.push(rx.recv().await.expect("subscriber open"));
        }
    })
    .await
    .expect("the messages that fit arrive");
    tokio::time::sleep(Duration::from_millis(300)).await;
    while let Ok(n) = rx.try_recv() {
        got.push(n);
    }
    assert_eq!(got, vec![512 << 10, 10], "the 2 MiB message is dropped");
    let _ = sender.close().await;
    let _ = receiver.close().await;
}
