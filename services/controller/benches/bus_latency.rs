//! Sensor → command latency through the bus: a stand-in plant (this process) publishes a
//! JointState and times until the TorqueCommand answering its sequence arrives from the real
//! handsync-controller (child process, `--trigger state`, ACTIVE with the built-in approach),
//! next to the bare zenoh hop measured in the same run: a pong child process (this bench
//! binary re-executed with `--pong`) that echoes the state's bytes back. The controller runs
//! twice: woken by each state (default) and with `--spin` (loop and publisher threads
//! busy-poll their slots: no thread wake-up on the path).
//!
//!     cargo bench -p handsync-controller --bench bus_latency [-- --count 5000]
//!
//! Added latency = controller round trip − bare round trip (medians, and p99).

use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use handsync_bus::testing::{free_port, listening_peer};
use handsync_bus::zenoh::qos::{CongestionControl, Priority};
use handsync_bus::zenoh::{self, Wait};
use handsync_bus::{Keys, Percentiles};
use handsync_hand::{Finger, HandModel};
use handsync_proto::v1 as pb;
use prost::Message;

fn pose() -> [f64; 16] {
    let mut q = [0.0; 16];
    for i in 0..3 {
        q[i * 4..i * 4 + 4].copy_from_slice(&[0.0, 0.4, 0.4, 0.3]);
    }
    q[12..16].copy_from_slice(&[0.9, 0.3, 0.3, 0.3]);
    q
}

fn centre(q: &[f64; 16]) -> [f64; 3] {
    let m = HandModel::allegro_left();
    let mut c = [0.0; 3];
    for f in Finger::ALL {
        let qi =
            nalgebra::SVector::<f64, 4>::from_column_slice(&q[f.index() * 4..f.index() * 4 + 4]);
        let x = m.fingertip_position(f, &qi);
        for k in 0..3 {
            c[k] += x[k] / 4.0;
        }
    }
    c
}

fn state(seq: u64, q: &[f64; 16]) -> Vec<u8> {
    pb::JointState {
        header: Some(pb::Header {
            sequence: seq,
            stamp_ns: seq * 1_000_000,
            source: "bench/plant".into(),
            clock: pb::Clock::Sim as i32,
        }),
        position: q.to_vec(),
        velocity: vec![0.0; 16],
        measured_torque: vec![0.0; 16],
        wrist_angle: 0.0,
    }
    .encode_to_vec()
}

fn isolated_connect(endpoint: &str) -> zenoh::Config {
    let mut c = zenoh::Config::default();
    let set = |c: &mut zenoh::Config, k: &str, v: &str| c.insert_json5(k, v).expect(k);
    set(&mut c, "mode", "\"peer\"");
    set(&mut c, "connect/endpoints", &format!("[\"{endpoint}\"]"));
    set(&mut c, "listen/endpoints", "[]");
    set(&mut c, "scouting/multicast/enabled", "false");
    set(&mut c, "scouting/gossip/enabled", "false");
    c
}

/// The pong child: echoes each joint state's bytes on the pong key.
fn pong(endpoint: &str) {
    let keys = Keys::new("left").expect("keys");
    let session = zenoh::open(isolated_connect(endpoint))
        .wait()
        .expect("session");
    let publisher = session
        .declare_publisher(keys.bus_pong())
        .priority(Priority::RealTime)
        .congestion_control(CongestionControl::Drop)
        .express(true)
        .wait()
        .expect("pong publisher");
    let _sub = session
        .declare_subscriber(keys.joints_state())
        .callback(move |s| {
            let _ = publisher.put(s.payload().clone()).wait();
        })
        .wait()
        .expect("pong subscriber");
    loop {
        std::thread::sleep(Duration::from_secs(1));
    }
}

struct Plant {
    session: zenoh::Session,
    keys: Keys,
    state: zenoh::pubsub::Publisher<'static>,
}

/// Round trips: publish state `seq`, wait for `answer(bytes) == seq` on `reply_key`.
fn measure(
    plant: &Plant,
    reply_key: String,
    answer: fn(&[u8]) -> Option<u64>,
    warmup: usize,
    count: usize,
    before_each: &dyn Fn(),
) -> (Percentiles, usize) {
    let (tx, rx) = mpsc::channel::<(u64, Instant)>();
    let _sub = plant
        .session
        .declare_subscriber(reply_key)
        .callback(move |s| {
            let t = Instant::now();
            if let Some(seq) = answer(&s.payload().to_bytes()) {
                let _ = tx.send((seq, t));
            }
        })
        .wait()
        .expect("reply subscriber");
    let q = pose();
    let mut seq = 1_000_000 * (1 + rand_seq());
    let mut rtts = Vec::with_capacity(count);
    let mut lost = 0;
    let mut i = 0;
    while rtts.len() < count {
        before_each();
        seq += 1;
        let bytes = state(seq, &q);
        let t0 = Instant::now();
        plant.state.put(bytes).wait().expect("put");
        let deadline = t0 + Duration::from_millis(200);
        let got = loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match rx.recv_timeout(left) {
                Ok((s, t)) if s == seq => break Some(t - t0),
                Ok(_) => continue,
                Err(_) => break None,
            }
        };
        match got {
            Some(d) if i >= warmup => rtts.push(d),
            Some(_) => {}
            None => lost += 1,
        }
        i += 1;
        // ~1 kHz pacing, like a plant. Sleeping, not spinning: on a 2-core machine a spinning
        // plant takes a core from the responder and its zenoh threads (measured here: the bare
        // hop's median went from ≈ 50 µs to ≈ 270 µs with a yield loop).
        let next = t0 + Duration::from_micros(1000);
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    (Percentiles::of(&mut rtts).expect("samples"), lost)
}

fn rand_seq() -> u64 {
    (std::process::id() as u64) % 1000
}

fn kill(mut c: Child) {
    // SAFETY: signalling our own child by its pid.
    unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
    let _ = c.wait();
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--pong") {
        pong(&args[i + 1]);
        return;
    }
    let count = args
        .iter()
        .position(|a| a == "--count")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(5000usize);
    let warmup = 500;
    let rt = tokio::runtime::Runtime::new().expect("runtime");
    let (session, endpoint) = rt.block_on(listening_peer()).expect("listening peer");
    let keys = Keys::new("left").expect("keys");
    let state_pub = session
        .declare_publisher(keys.joints_state())
        .priority(Priority::RealTime)
        .congestion_control(CongestionControl::Drop)
        .express(true)
        .wait()
        .expect("state publisher");
    let plant = Plant {
        session,
        keys: keys.clone(),
        state: state_pub,
    };

    // 1. Bare hop: pong process.
    let pong_child = Command::new(std::env::current_exe().expect("exe"))
        .args(["--pong", &endpoint])
        .stdout(Stdio::null())
        .spawn()
        .expect("pong child");
    std::thread::sleep(Duration::from_millis(500));
    let bare_hop = || {
        measure(
            &plant,
            keys.bus_pong(),
            |b| pb::JointState::decode(b).ok()?.header.map(|h| h.sequence),
            warmup,
            count,
            &|| {},
        )
    };
    let (bare, bare_lost) = bare_hop();
    // The same hop with both CPUs kept out of idle by two nice-19 spinner threads: the
    // baseline for `--spin`, whose busy threads do the same (on a VM most of the idle bare
    // hop is the vCPUs' wake-up from halt).
    let (bare_busy, bare_busy_lost) = with_spinners(2, bare_hop);
    kill(pong_child);

    // 2. The controller (release build of the real binary), state trigger, ACTIVE: woken by
    // the state's arrival, then with --spin (busy-polling loop and publisher threads).
    let (ctrl_rtt, ctrl_lost) = controller_round_trip(&plant, &endpoint, &[], warmup, count);
    let (spin_rtt, spin_lost) =
        controller_round_trip(&plant, &endpoint, &["--spin"], warmup, count);

    println!("sensor → command round trip, {count} samples each after {warmup} warm-up (µs)");
    println!("{}", Percentiles::header());
    println!("{}", bare.row("bare zenoh hop (pong process)"));
    println!("{}", ctrl_rtt.row("handsync-controller (trigger state)"));
    println!("{}", bare_busy.row("bare hop, 2 nice-19 spinners"));
    println!("{}", spin_rtt.row("handsync-controller --spin"));
    for (name, rtt, lost, base, base_name, base_lost) in [
        ("woken", &ctrl_rtt, ctrl_lost, &bare, "bare hop", bare_lost),
        (
            "--spin",
            &spin_rtt,
            spin_lost,
            &bare_busy,
            "bare hop with spinners",
            bare_busy_lost,
        ),
    ] {
        println!(
            "added latency ({name}, over the {base_name}): median {:.1} µs, p99 {:.1} µs (goal: median ≤ 20 µs); lost: bare {base_lost}, controller {lost}",
            rtt.p50 - base.p50,
            rtt.p99 - base.p99,
        );
    }
}

/// Runs `f` while `n` lowest-priority (nice 19) threads busy-loop.
fn with_spinners<T>(n: usize, f: impl FnOnce() -> T) -> T {
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let threads: Vec<_> = (0..n)
        .map(|_| {
            let stop = stop.clone();
            std::thread::spawn(move || {
                // SAFETY: setpriority on this thread (tid 0 = the caller on Linux).
                unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, 19) };
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    std::hint::spin_loop();
                }
            })
        })
        .collect();
    let out = f();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    for t in threads {
        let _ = t.join();
    }
    out
}

/// Round trips through a handsync-controller child started with `extra` flags.
fn controller_round_trip(
    plant: &Plant,
    endpoint: &str,
    extra: &[&str],
    warmup: usize,
    count: usize,
) -> (Percentiles, usize) {
    let keys = &plant.keys;
    let listen = format!("tcp/127.0.0.1:{}", free_port().expect("port"));
    let models = std::env::temp_dir().join(format!("handsync-ctrl-bench-{}", std::process::id()));
    let ctrl = Command::new(env!("CARGO_BIN_EXE_handsync-controller"))
        .args([
            "--connect",
            endpoint,
            "--listen",
            &listen,
            "--status-every",
            "0",
        ])
        .args(["--trigger", "state"])
        .args(extra)
        .env("HANDSYNC_MODELS_DIR", &models)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .spawn()
        .expect("controller child");
    std::thread::sleep(Duration::from_millis(500));
    let c = centre(&pose());
    let object = pb::ObjectState {
        position: Some(pb::Vec3 {
            x: c[0],
            y: c[1],
            z: c[2],
        }),
        name: "bench".into(),
        frame: "palm".into(),
        ..Default::default()
    }
    .encode_to_vec();
    let obj_key = plant.keys.object_state();
    let session = plant.session.clone();
    let publish_object = move || {
        let _ = session.put(obj_key.clone(), object.clone()).wait();
    };
    // Commands must be ACTIVE ones: only those are accepted as answers.
    let result = measure(
        plant,
        keys.joints_command(),
        |b| {
            let c = pb::TorqueCommand::decode(b).ok()?;
            (c.mode == pb::ControlMode::Active as i32).then_some(c.state_sequence)
        },
        warmup,
        count,
        &publish_object,
    );
    kill(ctrl);
    let _ = std::fs::remove_dir_all(&models);

    result
}
