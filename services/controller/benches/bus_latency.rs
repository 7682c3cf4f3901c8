//! Sensor → command latency through the bus: a stand-in plant (this process) publishes a
//! JointState and times until the TorqueCommand answering its sequence arrives from the real
//! handsync-controller (child process, `--trigger state`, ACTIVE with the built-in approach),
//! next to the bare zenoh hop measured in the same run: a pong child process (this bench
//! binary re-executed with `--pong`) that echoes the state's bytes back from its zenoh
//! callback (zenoh's z_ping/z_pong pattern). The controller runs in each release mode:
//! `--trigger state` (the loop thread woken by each state, the publisher thread by each
//! command), `--trigger callback` (the cycle and the publish in zenoh's callback thread, as
//! the pong does), and `--trigger state --spin` (loop and publisher threads busy-poll their
//! slots). The busy modes are compared with the bare hop under two nice-19 spinner threads
//! (on a VM most of an idle hop is the vCPUs' wake-up from halt), and the callback mode is
//! measured under the same spinners too.
//!
//!     cargo bench -p handsync-controller --bench bus_latency [-- --count 2000 --rounds 3]
//!
//! Added latency = controller round trip − bare round trip (medians, and p99). The row "in
//! process" times the controller's own CPU work on the callback path with no bus (decode +
//! validate, the cycle through `CallbackLoop::on_state`, encode): what the added latency is
//! made of beyond it is thread scheduling and zenoh.

use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use handsync_bus::testing::{free_port, isolated_config, listening_peer};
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

/// The pong child: echoes each joint state's bytes on the pong key.
fn pong(endpoint: &str) {
    let keys = Keys::new("left").expect("keys");
    let session = zenoh::open(isolated_config(&[], &[endpoint.to_string()]).expect("config"))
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
) -> (Vec<Duration>, usize) {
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
    (rtts, lost)
}

fn rand_seq() -> u64 {
    (std::process::id() as u64) % 1000
}

fn kill(mut c: Child) {
    handsync_bus::testing::sigterm_pid(c.id());
    let _ = c.wait();
}

/// The controller process's own share of the callback path, with no bus: decode and validate
/// the JointState bytes (as the typed subscriber does), build the loop's sample, run the cycle
/// through the library's `CallbackLoop::on_state` (ACTIVE, the built-in approach, 4 adaptive
/// fingers, pinv IK), encode the TorqueCommand. Per iteration, after a warm-up.
fn in_process_callback_path(count: usize) -> Percentiles {
    use handsync_controller::{
        AdaptiveFinger, AdaptiveGains, AdaptiveLaw, AnyFingerController, CallbackLoop, ControlLoop,
        CoupledDs, HandConfig, HandController, HandFinger, IkPath, LoopConfig, NoGravity,
        ObjectSample, PlanFeed, ReferenceModel, StateSample, Trigger, loop_slots, now_ns,
    };
    let model = std::sync::Arc::new(HandModel::allegro_left());
    let fingers = std::array::from_fn(|_| {
        let law = AdaptiveLaw::new(
            ReferenceModel::default(),
            Default::default(),
            AdaptiveGains::default(),
        )
        .expect("law");
        AnyFingerController::Adaptive(AdaptiveFinger::new(
            law,
            IkPath::PseudoInverse(Default::default()),
        ))
    });
    let hand = HandController::new(
        HandFinger::all(model.clone()),
        fingers,
        CoupledDs::default(),
        NoGravity,
        HandConfig::default(),
    )
    .expect("hand");
    let control = ControlLoop::new(
        hand,
        LoopConfig {
            period_ns: 1_000_000,
            stale_periods: 1_000,
            trigger: Trigger::Callback,
        },
    )
    .expect("loop");
    let (mut bus, io) = loop_slots();
    let q = pose();
    let mut feed = PlanFeed::new(
        HandFinger::all(model),
        handsync_controller::DEFAULT_APPROACH_DEPTH,
    )
    .expect("feed");
    feed.on_object(&ObjectSample {
        position: centre(&q),
        valid: true,
    })
    .expect("object");
    let cb = CallbackLoop::new(control, io, bus.command);
    let mut times = Vec::with_capacity(count);
    for seq in 1..=(count + 1000) as u64 {
        let bytes = state(seq, &q);
        let t0 = Instant::now();
        let m: pb::JointState = handsync_bus::decode(&bytes).expect("valid state");
        let h = m.header.as_ref().expect("header");
        let sample = StateSample::new(&m.position, &m.velocity, h.sequence, h.stamp_ns, now_ns())
            .expect("sample");
        if let Some(plan) = feed.on_state(&sample).expect("approach") {
            bus.plan.write(plan);
        }
        bus.state.write(sample);
        let c = cb.on_state(now_ns()).expect("a command");
        let out = pb::TorqueCommand {
            header: None,
            torque: c.torque.to_vec(),
            state_sequence: c.state_sequence,
            mode: pb::ControlMode::Active as i32,
        }
        .encode_to_vec();
        std::hint::black_box(out);
        if seq > 1000 {
            times.push(t0.elapsed());
        }
    }
    Percentiles::of(&mut times).expect("samples")
}

/// The modes measured, in the order of each round: (name, controller flags or `None` for the
/// bare hop, with two nice-19 spinners).
const MODES: [(&str, Option<&[&str]>, bool); 6] = [
    ("bare zenoh hop (pong process)", None, false),
    (
        "handsync-controller --trigger state",
        Some(&["--trigger", "state"]),
        false,
    ),
    (
        "handsync-controller --trigger callback",
        Some(&["--trigger", "callback"]),
        false,
    ),
    ("bare hop, 2 nice-19 spinners", None, true),
    (
        "handsync-controller --spin",
        Some(&["--trigger", "state", "--spin"]),
        true,
    ),
    (
        "--trigger callback, 2 nice-19 spinners",
        Some(&["--trigger", "callback"]),
        true,
    ),
];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--pong") {
        pong(&args[i + 1]);
        return;
    }
    let flag = |name: &str, default: usize| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|s| s.parse().ok())
            .unwrap_or(default)
    };
    let count = flag("--count", 2000);
    let rounds = flag("--rounds", 3);
    let warmup = 300;
    let in_process = in_process_callback_path(20_000);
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
    // The pong process stays up (idle between its rounds).
    let pong_child = Command::new(std::env::current_exe().expect("exe"))
        .args(["--pong", &endpoint])
        .stdout(Stdio::null())
        .spawn()
        .expect("pong child");
    std::thread::sleep(Duration::from_millis(500));

    // Rounds interleave the modes so that the machine's drift falls on all of them alike; each
    // mode's samples are pooled over the rounds.
    let mut samples: Vec<Vec<Duration>> = vec![Vec::new(); MODES.len()];
    let mut lost = [0usize; MODES.len()];
    let mut round_medians: Vec<Vec<f64>> = vec![Vec::new(); MODES.len()];
    for _ in 0..rounds {
        for (i, (_, flags, spinners)) in MODES.iter().enumerate() {
            let once = || match flags {
                None => measure(
                    &plant,
                    keys.bus_pong(),
                    |b| pb::JointState::decode(b).ok()?.header.map(|h| h.sequence),
                    warmup,
                    count,
                    &|| {},
                ),
                Some(flags) => controller_round_trip(&plant, &endpoint, flags, warmup, count),
            };
            let (mut got, l) = if *spinners {
                with_spinners(2, once)
            } else {
                once()
            };
            lost[i] += l;
            round_medians[i].push(Percentiles::of(&mut got.clone()).expect("samples").p50);
            samples[i].append(&mut got);
        }
    }
    kill(pong_child);
    let stats: Vec<Percentiles> = samples
        .iter_mut()
        .map(|s| Percentiles::of(s).expect("samples"))
        .collect();

    println!(
        "sensor → command round trip, {rounds} interleaved rounds of {count} samples per mode after {warmup} warm-up, pooled (µs)"
    );
    println!("{}", Percentiles::header());
    for ((name, _, _), p) in MODES.iter().zip(&stats) {
        println!("{}", p.row(name));
    }
    println!("{}", in_process.row("in process: decode + cycle + encode"));
    for ((name, _, _), m) in MODES.iter().zip(&round_medians) {
        let m: Vec<String> = m.iter().map(|x| format!("{x:.1}")).collect();
        println!("  median per round, {name}: {}", m.join(" / "));
    }
    // (mode, its baseline): the woken modes over the idle bare hop, the busy ones over the
    // bare hop with spinners.
    for (i, base) in [(1, 0), (2, 0), (4, 3), (5, 3)] {
        let (rtt, b) = (&stats[i], &stats[base]);
        println!(
            "added latency ({}, over the {}): median {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs (goal: median ≤ 20, p99 ≤ 50); lost: bare {}, controller {}",
            MODES[i].0,
            MODES[base].0,
            rtt.p50 - b.p50,
            rtt.p99 - b.p99,
            rtt.p999 - b.p999,
            lost[base],
            lost[i],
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

/// Round trips through a handsync-controller child started with `flags`.
fn controller_round_trip(
    plant: &Plant,
    endpoint: &str,
    flags: &[&str],
    warmup: usize,
    count: usize,
) -> (Vec<Duration>, usize) {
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
        .args(flags)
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
