//! The bus fuzzer (issue 17, item 2): the real sim, controller, grasp and monitor binaries on
//! an isolated loopback bus, and for every key each of them subscribes to (and the grasp
//! service's `grasp/solve` queryable) a stream of hostile payloads: random bytes, truncated
//! and bit-flipped valid messages, NaN / ±inf / 1e300 in numeric fields, oversized arrays,
//! wrong enum values, replayed and out-of-order header sequences.
//!
//! Asserted: every service stays alive (no exit, liveliness token still there); the bad
//! payloads are counted in each service's health (decode errors + invalid, per key); each
//! service's resident memory stays bounded (< 256 MiB above where it started); and a good
//! message still works afterwards (the sim publishes joint states, the controller answers
//! them, grasp/solve answers a valid query, the monitor serves its frame).
//!
//! CI runs `FUZZ_BUS_COUNT` payloads (default 2,000); the long form runs 100,000:
//! `cargo test --test fuzz_bus -- --ignored --nocapture` (or any count through
//! `FUZZ_BUS_COUNT`). Both print, per key: sent, and what the service counted. The service
//! binaries are looked up beside `handsync` or in `HANDSYNC_BIN_DIR`; without them: SKIPPED.

mod support;
use support::{endpoint, linked, service};

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use handsync_bus::testing::{ServiceProcess, free_port, listening_peer, within};
use handsync_bus::{Keys, Node, NodeOptions};
use handsync_proto::v1 as pb;
use prost::Message;

fn spawn(bin: &Path, listen: &str, connect: &[&str], args: &[&str]) -> ServiceProcess {
    ServiceProcess::spawn(
        linked(bin, listen, connect, args)
            .env_remove("HANDSYNC_MONITOR_TOKEN")
            .env("RUST_LOG", "error")
            .stdout(Stdio::null()),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// A small deterministic generator (xorshift64*): the same seed, the same payloads.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn f64(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next() as u8).collect()
    }
}

/// The message type a key carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    JointState,
    TorqueCommand,
    Disturbance,
    WristProfile,
    ObjectState,
    GraspPlan,
    TaskGoal,
    ContactFrame,
    ControllerTelemetry,
    LabStatus,
    JobProgress,
    GraspProblem,
}

/// How a numeric field is poisoned (a third of the "bad number" payloads each).
const BAD: [f64; 4] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300];

fn v3(x: f64, y: f64, z: f64) -> Option<pb::Vec3> {
    Some(pb::Vec3 { x, y, z })
}

fn header(seq: u64, source: &str) -> Option<pb::Header> {
    Some(pb::Header {
        stamp_ns: handsync_bus::wall_clock_ns(),
        sequence: seq,
        source: source.into(),
        clock: pb::Clock::Wall as i32,
    })
}

fn contact(rng: &mut Rng, finger: i32) -> pb::ContactFrame {
    pb::ContactFrame {
        header: header(1, "fuzz/x"),
        finger,
        status: pb::ContactStatus::InContact as i32,
        point: v3(0.05 + 0.01 * rng.f64(), 0.02 * rng.f64(), 0.04),
        normal: v3(0.0, 0.0, 1.0),
        tangent: v3(1.0, 0.0, 0.0),
        bitangent: v3(0.0, 1.0, 0.0),
        frame: "palm".into(),
        force: 1.0,
    }
}

/// One message of `kind`: valid (`poison` = None), with a bad number, an oversized array
/// (`n` values) or a wrong enum value.
#[derive(Clone, Copy)]
enum Poison {
    None,
    Number(f64),
    Oversized(usize),
    Enum(i32),
}

fn message(kind: Kind, rng: &mut Rng, seq: u64, source: &str, poison: Poison) -> Vec<u8> {
    let bad = |x: f64| match poison {
        Poison::Number(b) => b,
        _ => x,
    };
    let n16 = match poison {
        Poison::Oversized(n) => n,
        _ => 16,
    };
    let en = |x: i32| match poison {
        Poison::Enum(e) => e,
        _ => x,
    };
    let h = header(seq, source);
    match kind {
        Kind::JointState => pb::JointState {
            header: h,
            position: (0..n16)
                .map(|i| if i == 3 { bad(0.1) } else { 0.1 })
                .collect(),
            velocity: vec![0.0; n16],
            measured_torque: vec![],
            wrist_angle: 0.0,
        }
        .encode_to_vec(),
        Kind::TorqueCommand => pb::TorqueCommand {
            header: h,
            torque: (0..n16)
                .map(|i| if i == 5 { bad(0.01) } else { 0.0 })
                .collect(),
            state_sequence: seq,
            mode: en(pb::ControlMode::Active as i32),
        }
        .encode_to_vec(),
        Kind::Disturbance => pb::Disturbance {
            header: h,
            kind: en(pb::DisturbanceKind::PushObject as i32),
            finger: pb::Finger::Index as i32,
            duration_s: 0.01,
            vector: v3(bad(0.1), 0.0, 0.0),
            mass_fraction: 0.0,
            frame: String::new(),
        }
        .encode_to_vec(),
        Kind::WristProfile => pb::WristProfile {
            header: h,
            target_angle: bad(0.0),
            duration_s: 1.0,
        }
        .encode_to_vec(),
        Kind::ObjectState => pb::ObjectState {
            header: h,
            name: "cuboid".into(),
            position: v3(0.055, 0.0, bad(0.035)),
            orientation: Some(pb::Quat {
                w: 1.0,
                ..Default::default()
            }),
            frame: "palm".into(),
            ..Default::default()
        }
        .encode_to_vec(),
        Kind::GraspPlan => pb::GraspPlan {
            header: h,
            status: en(pb::GraspStatus::ForceClosure as i32),
            eta: bad(0.1),
            fingers: (0..n16.min(100_000) / 4)
                .map(|i| pb::FingerPlan {
                    finger: en((i % 4 + 1) as i32),
                    x1: v3(0.05, 0.0, 0.04),
                    x2: v3(0.05, 0.0, 0.03),
                    lambda: v3(1.0, 0.0, 0.0),
                    coupled: true,
                })
                .collect(),
            ..Default::default()
        }
        .encode_to_vec(),
        Kind::TaskGoal => pb::TaskGoal {
            header: h,
            z_desired: bad(0.5),
            name: "fuzz".into(),
            ..Default::default()
        }
        .encode_to_vec(),
        Kind::ContactFrame => {
            let mut c = contact(rng, en(pb::Finger::Index as i32));
            c.header = h;
            c.force = bad(1.0);
            c.encode_to_vec()
        }
        Kind::ControllerTelemetry => pb::ControllerTelemetry {
            header: h,
            z_coupling: bad(0.5),
            mode: en(pb::ControlMode::Active as i32),
            fingers: (0..n16 / 4)
                .map(|_| pb::FingerTelemetry::default())
                .collect(),
            ..Default::default()
        }
        .encode_to_vec(),
        Kind::LabStatus => pb::LabStatus {
            header: h,
            experiment: "<script>fuzz</script>".into(),
            attempt: 1,
            successes: en(1) as u32,
            ..Default::default()
        }
        .encode_to_vec(),
        Kind::JobProgress => pb::JobProgress {
            header: h,
            job_id: "fuzz-1".into(),
            state: en(pb::JobState::Running as i32),
            trials_total: 4,
            best_log_likelihood: bad(-1.0),
            ..Default::default()
        }
        .encode_to_vec(),
        Kind::GraspProblem => pb::GraspProblem {
            header: h,
            contacts: (0..n16.min(200_000) / 4)
                .map(|i| contact(rng, (i % 4 + 1) as i32))
                .collect(),
            object_com: v3(0.055, 0.0, bad(0.035)),
            nominal_friction: 0.5,
            model: en(0),
            ..Default::default()
        }
        .encode_to_vec(),
    }
}

/// One hostile payload for `kind`, and the name of its class.
fn hostile(kind: Kind, rng: &mut Rng, seq: u64) -> (Vec<u8>, &'static str) {
    let valid = |rng: &mut Rng| message(kind, rng, seq, "fuzz/x", Poison::None);
    match rng.below(20) {
        0..=3 => {
            let n = rng.below(512);
            (rng.bytes(n), "random bytes")
        }
        4..=6 => {
            let mut b = valid(rng);
            let cut = rng.below(b.len().max(1));
            b.truncate(cut);
            (b, "truncated")
        }
        7..=9 => {
            let mut b = valid(rng);
            for _ in 0..1 + rng.below(8) {
                if !b.is_empty() {
                    let i = rng.below(b.len());
                    b[i] ^= 1 << rng.below(8);
                }
            }
            (b, "bit-flipped")
        }
        10..=13 => {
            let b = BAD[rng.below(BAD.len())];
            (
                message(kind, rng, seq, "fuzz/x", Poison::Number(b)),
                "NaN/inf/1e300",
            )
        }
        14 => {
            // Oversized arrays: 10k–100k values (80–800 kB), one payload in twenty.
            let n = 10_000 + rng.below(90_000);
            (
                message(kind, rng, seq, "fuzz/x", Poison::Oversized(n)),
                "oversized",
            )
        }
        15..=16 => {
            let e = [-1, 7, 99, i32::MAX, i32::MIN][rng.below(5)];
            (
                message(kind, rng, seq, "fuzz/x", Poison::Enum(e)),
                "wrong enum",
            )
        }
        _ => {
            // Replayed or out of order, under the real controller's name.
            let s = [0, 1, seq / 2, u64::MAX][rng.below(4)];
            (
                message(kind, rng, s, "controller/main", Poison::None),
                "replayed/out-of-order",
            )
        }
    }
}

/// Resident memory of a process, kB (Linux).
fn rss_kb(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    s.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// decode_errors + invalid per key, from a service's health.
fn bad_counted(h: &pb::Health) -> BTreeMap<String, (u64, u64)> {
    h.counters
        .iter()
        .filter(|c| c.received > 0 || c.decode_errors + c.invalid > 0)
        .map(|c| (c.key.clone(), (c.received, c.decode_errors + c.invalid)))
        .collect()
}

async fn fuzz(count: usize) {
    let names = ["sim", "controller", "grasp", "monitor"];
    let bins: Option<Vec<PathBuf>> = names.iter().map(|n| service(n)).collect();
    let Some(bins) = bins else {
        eprintln!("SKIPPED: the service binaries are not built (cargo build --workspace --bins)");
        return;
    };
    let (session, fuzzer) = listening_peer().await.expect("fuzzer peer");
    let node = Node::with_session(session, "left", "fuzz", "x", NodeOptions::default())
        .await
        .unwrap();
    let keys = Keys::new("left").unwrap();
    let (_h, mut health) = node
        .subscribe_channel::<pb::Health>(&keys.health_all(), 4096)
        .await
        .unwrap();
    let (_s, mut states) = node
        .subscribe_channel::<pb::JointState>(&keys.joints_state(), 1 << 16)
        .await
        .unwrap();
    let (_c, mut commands) = node
        .subscribe_channel::<pb::TorqueCommand>(&keys.joints_command(), 1 << 16)
        .await
        .unwrap();
    let eps: Vec<String> = names.iter().map(|_| endpoint()).collect();
    let http = format!("127.0.0.1:{}", free_port().unwrap());
    let others = |i: usize| -> Vec<&str> {
        let mut v: Vec<&str> = eps
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, e)| e.as_str())
            .collect();
        v.push(&fuzzer);
        v
    };
    let mut children = vec![
        spawn(&bins[0], &eps[0], &others(0), &["--scene", "hand"]),
        spawn(&bins[1], &eps[1], &others(1), &["--status-every", "0"]),
        spawn(&bins[2], &eps[2], &others(2), &[]),
        spawn(&bins[3], &eps[3], &others(3), &["--http", &http]),
    ];
    // Every service up: a health from each.
    let mut up = std::collections::BTreeSet::new();
    within(Duration::from_secs(60), async {
        while up.len() < names.len() {
            let (_, h) = health.recv().await.expect("health");
            up.insert(h.service.clone());
        }
    })
    .await
    .unwrap_or_else(|_| panic!("services up within 60 s: {up:?}"));
    let rss0: Vec<Option<u64>> = children
        .iter_mut()
        .map(|c| c.child().id().and_then(rss_kb))
        .collect();

    let targets: Vec<(&str, String, Kind)> = vec![
        ("sim", keys.joints_command(), Kind::TorqueCommand),
        ("sim", keys.sim_disturbance(), Kind::Disturbance),
        ("sim", keys.sim_wrist(), Kind::WristProfile),
        ("controller+grasp", keys.joints_state(), Kind::JointState),
        (
            "controller+grasp+monitor",
            keys.object_state(),
            Kind::ObjectState,
        ),
        ("controller+monitor", keys.grasp_plan(), Kind::GraspPlan),
        ("controller+grasp+monitor", keys.task_goal(), Kind::TaskGoal),
        (
            "grasp+monitor",
            keys.contact(pb::Finger::Index),
            Kind::ContactFrame,
        ),
        (
            "monitor",
            keys.debug_contact(pb::Finger::Thumb),
            Kind::ContactFrame,
        ),
        (
            "monitor",
            keys.controller_telemetry(),
            Kind::ControllerTelemetry,
        ),
        ("monitor", keys.lab_status(), Kind::LabStatus),
        (
            "monitor",
            handsync_bus::segmenter::job_progress("fuzz-1").unwrap(),
            Kind::JobProgress,
        ),
        ("grasp (queryable)", keys.grasp_solve(), Kind::GraspProblem),
    ];
    let mut publishers = Vec::new();
    for (_, key, _) in &targets {
        publishers.push(node.session().declare_publisher(key.clone()).await.unwrap());
    }
    let mut rng = Rng(0x5EED_F022_u64 ^ count as u64);
    let mut sent: BTreeMap<String, (u64, BTreeMap<&str, u64>)> = BTreeMap::new();
    let t0 = Instant::now();
    let mut replies = 0u64;
    for i in 0..count {
        let t = rng.below(targets.len());
        let (_, key, kind) = &targets[t];
        let (payload, class) = hostile(*kind, &mut rng, i as u64 + 1);
        let e = sent.entry(key.clone()).or_default();
        e.0 += 1;
        *e.1.entry(class).or_default() += 1;
        if *kind == Kind::GraspProblem {
            // The queryable: one query each, bounded; every one answered or timed out.
            if let Ok(r) = node
                .session()
                .get(key.as_str())
                .payload(payload)
                .timeout(Duration::from_secs(2))
                .await
            {
                while let Ok(reply) = r.recv_async().await {
                    replies += u64::from(reply.result().is_ok());
                }
            }
        } else {
            publishers[t].put(payload).await.unwrap();
        }
        if i % 500 == 499 {
            // Let the services drain between bursts (bounded queues drop the rest, counted).
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
    let fuzz_s = t0.elapsed().as_secs_f64();
    tokio::time::sleep(Duration::from_millis(1500)).await;

    // Alive: no exit, and a fresh health from each.
    for (c, name) in children.iter_mut().zip(names) {
        assert!(
            c.exited().expect("try_wait").is_none(),
            "{name} exited under fuzzing"
        );
    }
    while health.try_recv().is_ok() {}
    let mut last: BTreeMap<String, pb::Health> = BTreeMap::new();
    within(Duration::from_secs(20), async {
        while last.len() < names.len() {
            let (_, h) = health.recv().await.expect("health");
            if names.contains(&h.service.as_str()) {
                last.insert(h.service.clone(), h);
            }
        }
    })
    .await
    .expect("every service still reports health");
    let rss1: Vec<Option<u64>> = children
        .iter_mut()
        .map(|c| c.child().id().and_then(rss_kb))
        .collect();

    // A good message still works.
    while states.try_recv().is_ok() {}
    while commands.try_recv().is_ok() {}
    within(Duration::from_secs(10), states.recv())
        .await
        .expect("the sim still publishes joint states");
    within(Duration::from_secs(10), async {
        loop {
            let (_, c) = commands.recv().await.expect("commands");
            if c.header
                .as_ref()
                .is_some_and(|h| h.source == "controller/main")
            {
                break;
            }
        }
    })
    .await
    .expect("the controller still answers joint states");
    let good = pb::GraspProblem {
        contacts: [
            ([0.03, 0.0, 0.0], [-1.0, 0.0, 0.0]),
            ([-0.015, 0.026, 0.0], [0.5, -0.866, 0.0]),
            ([-0.015, -0.026, 0.0], [0.5, 0.866, 0.0]),
        ]
        .iter()
        .enumerate()
        .map(|(i, (p, n))| pb::ContactFrame {
            finger: i as i32 + 1,
            status: pb::ContactStatus::InContact as i32,
            point: v3(p[0], p[1], p[2]),
            normal: v3(n[0], n[1], n[2]),
            frame: "palm".into(),
            ..Default::default()
        })
        .collect(),
        object_com: v3(0.0, 0.0, 0.0),
        nominal_friction: 0.5,
        ..Default::default()
    };
    let r = node
        .session()
        .get(keys.grasp_solve())
        .payload(good.encode_to_vec())
        .timeout(Duration::from_secs(10))
        .await
        .unwrap();
    let reply = within(Duration::from_secs(15), r.recv_async())
        .await
        .expect("grasp/solve answers")
        .expect("a reply");
    let plan = pb::GraspPlan::decode(&*reply.result().expect("ok").payload().to_bytes())
        .expect("a GraspPlan");
    assert_ne!(
        plan.status,
        pb::GraspStatus::InvalidInput as i32,
        "a valid query after the fuzz: {}",
        plan.message
    );
    let frame = within(
        Duration::from_secs(10),
        tokio::net::TcpStream::connect(&http),
    )
    .await
    .expect("the monitor's HTTP port answers");
    assert!(frame.is_ok(), "the monitor serves HTTP after the fuzz");

    // The figures.
    eprintln!(
        "fuzz_bus: {count} payloads in {fuzz_s:.1} s; grasp/solve replies {replies}; per key sent (by class):"
    );
    for (key, (n, classes)) in &sent {
        eprintln!("  {n:>7}  {key}  {classes:?}");
    }
    let mut counted_total = 0;
    for (name, h) in &last {
        let counted = bad_counted(h);
        eprintln!("  {name}: per key (received, decode errors + invalid): {counted:?}");
        counted_total += counted.values().map(|(_, b)| b).sum::<u64>();
        let fuzzed_bad: u64 = counted
            .iter()
            .filter(|(k, _)| !k.contains("/health/"))
            .map(|(_, (_, b))| b)
            .sum();
        if *name != "grasp" || count >= 200 {
            assert!(
                fuzzed_bad > 0,
                "{name} counted none of the bad payloads: {counted:?}"
            );
        }
    }
    for ((name, a), b) in names.iter().zip(&rss0).zip(&rss1) {
        eprintln!("  {name}: RSS {a:?} kB → {b:?} kB");
        if let (Some(a), Some(b)) = (a, b) {
            assert!(
                *b < a + 256 * 1024,
                "{name}: memory grew from {a} kB to {b} kB"
            );
        }
    }
    eprintln!("  crashes: 0; bad payloads counted in health: {counted_total}");
    for (name, h) in &last {
        if *name == "sim" {
            eprintln!("  sim detail: {}", h.detail);
        }
    }
    for mut c in children {
        let _ = c.terminate(Duration::from_secs(10)).await;
    }
}

/// CI: a few thousand payloads (`FUZZ_BUS_COUNT`, default 2,000).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn services_survive_and_count_hostile_payloads_on_every_key() {
    let count = std::env::var("FUZZ_BUS_COUNT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2_000);
    fuzz(count).await;
}

/// The long form: 100,000 payloads (`cargo test --test fuzz_bus -- --ignored --nocapture`).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "long: 100,000 payloads"]
async fn long_fuzz_100k() {
    fuzz(100_000).await;
}
