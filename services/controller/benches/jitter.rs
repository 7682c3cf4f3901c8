//! Period jitter of the real handsync-controller at a fixed rate (`--trigger timer`): a
//! stand-in plant (this process) keeps the joint state fresh at 1 kHz so the loop runs ACTIVE
//! (built-in approach), for `--seconds` (default 60); on SIGTERM the controller prints its
//! jitter histogram (1 µs buckets, |actual − nominal period|) and deadline misses, which this
//! bench relays.
//!
//!     cargo bench -p handsync-controller --bench jitter [-- --seconds 60 --rate-hz 1000
//!         --rt-priority 80 --cpu 1]

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use handsync_bus::Keys;
use handsync_bus::testing::{free_port, listening_peer};
use handsync_bus::zenoh::Wait;
use handsync_bus::zenoh::qos::{CongestionControl, Priority};
use handsync_hand::{Finger, HandModel};
use handsync_proto::v1 as pb;
use prost::Message;

fn flag<T: std::str::FromStr>(args: &[String], name: &str, default: T) -> T {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seconds: f64 = flag(&args, "--seconds", 60.0);
    let rate: f64 = flag(&args, "--rate-hz", 1000.0);
    let prio: i32 = flag(&args, "--rt-priority", 0);
    let cpu: i64 = flag(&args, "--cpu", -1);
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
    let listen = format!("tcp/127.0.0.1:{}", free_port().expect("port"));
    let models = std::env::temp_dir().join(format!("handsync-ctrl-jitter-{}", std::process::id()));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_handsync-controller"));
    cmd.args([
        "--connect",
        &endpoint,
        "--listen",
        &listen,
        "--status-every",
        "0",
    ])
    .args(["--trigger", "timer", "--rate-hz", &rate.to_string()])
    .args(["--rt-priority", &prio.to_string()])
    .env("HANDSYNC_MODELS_DIR", &models)
    .env("RUST_LOG", "warn")
    .stdout(Stdio::piped());
    if cpu >= 0 {
        cmd.args(["--cpu", &cpu.to_string()]);
    }
    let mut child = cmd.spawn().expect("controller child");
    // Plant: a state every 1 ms, the object now and then.
    let m = HandModel::allegro_left();
    let mut q = [0.0; 16];
    for i in 0..3 {
        q[i * 4..i * 4 + 4].copy_from_slice(&[0.0, 0.4, 0.4, 0.3]);
    }
    q[12..16].copy_from_slice(&[0.9, 0.3, 0.3, 0.3]);
    let mut c = [0.0; 3];
    for f in Finger::ALL {
        let x = m.fingertip_position(
            f,
            &nalgebra::SVector::<f64, 4>::from_column_slice(&q[f.index() * 4..f.index() * 4 + 4]),
        );
        for k in 0..3 {
            c[k] += x[k] / 4.0;
        }
    }
    let object = pb::ObjectState {
        position: Some(pb::Vec3 {
            x: c[0],
            y: c[1],
            z: c[2],
        }),
        frame: "palm".into(),
        ..Default::default()
    }
    .encode_to_vec();
    let start = Instant::now();
    let mut seq = 0u64;
    while start.elapsed().as_secs_f64() < seconds + 1.0 {
        seq += 1;
        let msg = pb::JointState {
            header: Some(pb::Header {
                sequence: seq,
                stamp_ns: seq * 1_000_000,
                source: "bench/plant".into(),
                clock: pb::Clock::Sim as i32,
            }),
            position: q.to_vec(),
            velocity: vec![0.0; 16],
            measured_torque: vec![],
            wrist_angle: 0.0,
        };
        let _ = state_pub.put(msg.encode_to_vec()).wait();
        if seq % 100 == 1 {
            let _ = session.put(keys.object_state(), object.clone()).wait();
        }
        std::thread::sleep(Duration::from_micros(1000));
    }
    handsync_bus::testing::sigterm_pid(child.id());
    let mut out = String::new();
    if let Some(mut s) = child.stdout.take() {
        let _ = s.read_to_string(&mut out);
    }
    let _ = child.wait();
    let _ = std::fs::remove_dir_all(&models);
    println!(
        "handsync-controller --trigger timer --rate-hz {rate} for ~{seconds} s (+1 s start-up)"
    );
    for line in out.lines() {
        if let Some(rest) = line.strip_prefix("jitter: ") {
            println!("period jitter |actual − nominal| (µs, 1 µs buckets, upper edges): {rest}");
        } else if let Some(rest) = line.strip_prefix("jitter_hist_us: ") {
            println!("histogram (bucket lower edge µs : cycles):");
            for chunk in rest.split(' ').collect::<Vec<_>>().chunks(12) {
                println!("  {}", chunk.join("  "));
            }
        }
    }
}
