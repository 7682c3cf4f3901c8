//! A recording round trip: messages on the bus → `record` → MCAP (checked with the mcap
//! reader: topics, protobuf schemas, counts, contents) → `replay` → the same messages again,
//! without the command keys (task goals here) unless `include_commands`.

use handsync::record::{RecordOptions, ReplayOptions, record, replay};
use handsync_bus::testing::{
    DEFAULT_WAIT, layer_connecting_to, listening_peer, wait_until, within,
};
use handsync_bus::{BusConfig, BusLayer, Node, NodeOptions, Qos};
use handsync_proto::{JointState, TaskGoal};
use prost::Message;
use std::collections::BTreeMap;
use std::time::Duration;

fn js(i: u32) -> JointState {
    JointState {
        position: vec![f64::from(i); 16],
        velocity: vec![0.5; 16],
        ..Default::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn record_then_replay_round_trips_counts_and_contents() {
    let (session, endpoint) = listening_peer().await.unwrap();
    let node = Node::with_session(session, "left", "source", "s1", NodeOptions::default())
        .await
        .unwrap();
    let keys = node.keys().clone();
    let cfg = BusConfig::from_layers(
        BusLayer::default(),
        BusLayer::default(),
        layer_connecting_to(&endpoint),
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("handsync-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.mcap");

    let recorder = {
        let (cfg, path) = (cfg.clone(), path.clone());
        tokio::spawn(async move {
            let opts = RecordOptions {
                out: path,
                key: "handsync/left/**".into(),
                count: Some(27),
                duration: Some(Duration::from_secs(30)),
            };
            record(&cfg, opts).await
        })
    };
    let joints = node
        .publisher::<JointState>(&keys.joints_state(), Qos::Reliable)
        .await
        .unwrap();
    let goals = node
        .publisher::<TaskGoal>(&keys.task_goal(), Qos::Reliable)
        .await
        .unwrap();
    wait_until(DEFAULT_WAIT, async || {
        joints.has_subscribers().await && goals.has_subscribers().await
    })
    .await
    .unwrap();
    // A key outside the contract is skipped, not recorded.
    node.session()
        .put("handsync/left/unknown/thing", vec![1u8, 2, 3])
        .await
        .unwrap();
    let mut sent_js = Vec::new();
    for i in 0..20 {
        let mut m = js(i);
        joints.stamp(&mut m);
        joints.put_raw(m.encode_to_vec()).await.unwrap();
        sent_js.push(m);
    }
    let mut sent_goals = Vec::new();
    for i in 0..7 {
        let mut g = TaskGoal {
            z_desired: f64::from(i) / 10.0,
            name: format!("goal{i}"),
            ..Default::default()
        };
        goals.stamp(&mut g);
        goals.put_raw(g.encode_to_vec()).await.unwrap();
        sent_goals.push(g);
    }
    let stats = within(Duration::from_secs(30), recorder)
        .await
        .unwrap()
        .unwrap()
        .unwrap();
    assert_eq!(stats.messages, 27);
    assert_eq!(stats.skipped, 1);
    assert_eq!(stats.per_topic.get(&keys.joints_state()), Some(&20));
    assert_eq!(stats.per_topic.get(&keys.task_goal()), Some(&7));

    // The file, read back with the mcap crate: schemas carry the protobuf descriptors.
    let bytes = std::fs::read(&path).unwrap();
    let mut per_topic: BTreeMap<String, Vec<Vec<u8>>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "protobuf");
        let schema = m.channel.schema.as_ref().expect("schema");
        assert_eq!(schema.encoding, "protobuf");
        assert_eq!(&*schema.data, handsync_proto::FILE_DESCRIPTOR_SET);
        let expected_type = handsync_bus::message_type_of(&m.channel.topic).unwrap();
        assert_eq!(schema.name, expected_type);
        per_topic
            .entry(m.channel.topic.clone())
            .or_default()
            .push(m.data.into_owned());
    }
    let recorded_js: Vec<JointState> = per_topic[&keys.joints_state()]
        .iter()
        .map(|b| JointState::decode(&**b).unwrap())
        .collect();
    assert_eq!(recorded_js, sent_js);
    let recorded_goals: Vec<TaskGoal> = per_topic[&keys.task_goal()]
        .iter()
        .map(|b| TaskGoal::decode(&**b).unwrap())
        .collect();
    assert_eq!(recorded_goals, sent_goals);

    // Replays into a subscriber.
    let (_s1, mut rx_js) = node
        .subscribe_channel::<JointState>(&keys.joints_state(), 64)
        .await
        .unwrap();
    let (_s2, mut rx_goals) = node
        .subscribe_channel::<TaskGoal>(&keys.task_goal(), 64)
        .await
        .unwrap();
    // At the recorded rate: the command key (the task goals) is left out.
    let replayer = {
        let (cfg, path) = (cfg.clone(), path.clone());
        tokio::spawn(async move {
            let opts = ReplayOptions {
                path,
                speed: 1.0,
                include_commands: false,
            };
            replay(&cfg, opts).await
        })
    };
    let mut got_js = Vec::new();
    within(Duration::from_secs(30), async {
        while got_js.len() < 20 {
            got_js.push(rx_js.recv().await.expect("joint states").1);
        }
    })
    .await
    .expect("every replayed joint state arrives");
    let stats = within(DEFAULT_WAIT, replayer)
        .await
        .unwrap()
        .unwrap()
        .unwrap();
    assert_eq!((stats.sent, stats.commands_left_out), (20, 7));
    assert_eq!(got_js, sent_js);
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert!(rx_goals.try_recv().is_err(), "no task goal replayed");

    // With --include-commands: everything.
    let replayer = {
        let (cfg, path) = (cfg.clone(), path.clone());
        tokio::spawn(async move {
            let opts = ReplayOptions {
                path,
                speed: 1.0,
                include_commands: true,
            };
            replay(&cfg, opts).await
        })
    };
    let mut got_js = Vec::new();
    let mut got_goals = Vec::new();
    within(Duration::from_secs(30), async {
        while got_js.len() < 20 || got_goals.len() < 7 {
            tokio::select! {
                Some((_, m)) = rx_js.recv() => got_js.push(m),
                Some((_, m)) = rx_goals.recv() => got_goals.push(m),
            }
        }
    })
    .await
    .expect("every replayed message arrives");
    let stats = within(DEFAULT_WAIT, replayer)
        .await
        .unwrap()
        .unwrap()
        .unwrap();
    assert_eq!((stats.sent, stats.commands_left_out), (27, 0));
    assert_eq!(got_js, sent_js);
    assert_eq!(got_goals, sent_goals);
    node.stop().await.unwrap();
    let _ = std::fs::remove_dir_all(dir);
}

/// SIGTERM mid-recording (`handsync record`, the real binary): the recorder stops taking
/// samples, writes every one it had received and closes the file complete. The file reads
/// back whole (summary and footer), its messages are exactly 1..=k of what was published
/// (contiguous, nothing lost before the cut), k is every sample the recorder's subscriber
/// delivered (its printed `received`), and the count it printed is k.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_mid_recording_keeps_every_message_received_before_it() {
    use tokio::io::AsyncReadExt;
    let (session, endpoint) = listening_peer().await.unwrap();
    let node = Node::with_session(session, "left", "source", "s2", NodeOptions::default())
        .await
        .unwrap();
    let keys = node.keys().clone();
    let dir = std::env::temp_dir().join(format!("handsync-rec-term-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("term.mcap");
    let mut recorder = tokio::process::Command::new(env!("CARGO_BIN_EXE_handsync"))
        .args(["--connect", &endpoint, "--listen", "tcp/127.0.0.1:0"])
        .args(["record", "--key", "handsync/left/joints/**", "--out"])
        .arg(&path)
        .env_remove("HANDSYNC_CONFIG")
        .env_remove("HANDSYNC_ZENOH_CONFIG")
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::piped())
        .kill_on_drop(true)
        .spawn()
        .unwrap();
    let joints = node
        .publisher::<JointState>(&keys.joints_state(), Qos::Reliable)
        .await
        .unwrap();
    wait_until(Duration::from_secs(20), async || {
        joints.has_subscribers().await
    })
    .await
    .expect("the recorder subscribes");
    let mut seq = 0u32;
    let burst = async |n: u32, seq: &mut u32| {
        for _ in 0..n {
            *seq += 1;
            let mut m = js(*seq);
            joints.stamp(&mut m);
            joints.put_raw(m.encode_to_vec()).await.unwrap();
        }
    };
    burst(3000, &mut seq).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let settled = seq;
    // Mid-burst: TERM with samples in flight and in the recorder's queue.
    burst(1500, &mut seq).await;
    assert!(handsync_bus::testing::sigterm(&recorder));
    burst(1500, &mut seq).await;
    let mut out = String::new();
    let mut stdout = recorder.stdout.take().unwrap();
    let status = within(Duration::from_secs(30), async {
        let (s, _) = tokio::join!(recorder.wait(), stdout.read_to_string(&mut out));
        s.unwrap()
    })
    .await
    .expect("the recorder exits after SIGTERM");
    assert!(status.success(), "{status}: {out}");

    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .expect("a readable summary")
        .expect("the file was closed with its summary");
    let mut got = Vec::new();
    for m in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let m = m.expect("every message readable");
        let js = JointState::decode(&*m.data).expect("a JointState");
        got.push(js.position[0] as u32);
    }
    let k = got.len() as u32;
    assert_eq!(got, (1..=k).collect::<Vec<_>>(), "a contiguous prefix");
    // Drained: every sample the recorder's subscriber delivered is in the file.
    assert!(
        out.contains(&format!(
            "0 samples outside the contract skipped, {k} received"
        )),
        "recorded {k}, but the recorder received more: {out}"
    );
    assert!(k <= seq);
    assert_eq!(
        summary.stats.map(|s| s.message_count),
        Some(u64::from(k)),
        "summary statistics"
    );
    assert!(
        out.contains(&format!("recorded {k} messages")),
        "the recorder's count: {out}"
    );
    eprintln!(
        "SIGTERM mid-recording: {k} of {seq} published recorded ({settled} before the pause)"
    );
    node.stop().await.unwrap();
    let _ = std::fs::remove_dir_all(dir);
}
