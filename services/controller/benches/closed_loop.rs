//! The closed loop's real-time factor: the real `handsync-sim` in `--stepping lockstep` (the
//! cuboid scene: the controller's built-in approach closes the hand on it, the sim hands it
//! over) against the real `handsync-controller` in each release mode, on an isolated loopback
//! bus. In lockstep the sim steps as soon as the command answering its joint state arrives, so
//! the simulated seconds per wall second measure the whole sensor → torque path under load.
//!
//!     cargo build --release -p handsync-sim --bins
//!     cargo bench -p handsync-controller --bench closed_loop [-- --seconds 6 --rounds 3]
//!
//! RTF = simulated time advanced / wall time, over the joint states between 1 s of simulated
//! time and the end (start-up excluded); the modes alternate, `--rounds` times each.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use handsync_bus::testing::{free_port, isolated_config};
use handsync_bus::zenoh::{self, Wait};
use handsync_bus::{Keys, Percentiles};
use handsync_proto::v1 as pb;
use prost::Message;

fn arg(args: &[String], name: &str, default: f64) -> f64 {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn sim_binary() -> PathBuf {
    std::env::var_os("HANDSYNC_SIM_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_BIN_EXE_handsync-controller")).with_file_name("handsync-sim")
        })
}

fn kill(mut c: Child) {
    handsync_bus::testing::sigterm_pid(c.id());
    let _ = c.wait();
}

/// (wall time, simulated stamp) of every joint state seen.
type Seen = Arc<Mutex<Vec<(Instant, u64)>>>;

/// One closed-loop run: RTF, the wall time between consecutive states, the states counted.
fn run(trigger: &str, seconds: f64) -> (f64, Percentiles, usize) {
    let sim_listen = format!("tcp/127.0.0.1:{}", free_port().expect("port"));
    let ctrl_listen = format!("tcp/127.0.0.1:{}", free_port().expect("port"));
    let models = std::env::temp_dir().join(format!("handsync-closed-loop-{}", std::process::id()));
    let sim = Command::new(sim_binary())
        .args(["--listen", &sim_listen, "--stepping", "lockstep"])
        .args(["--scene", "cuboid", "--duration", &seconds.to_string()])
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .spawn()
        .expect("handsync-sim (cargo build --release -p handsync-sim --bins, or HANDSYNC_SIM_BIN)");
    std::thread::sleep(Duration::from_millis(300));
    let session =
        zenoh::open(isolated_config(&[], std::slice::from_ref(&sim_listen)).expect("config"))
            .wait()
            .expect("session");
    let keys = Keys::new("left").expect("keys");
    let seen: Seen = Arc::new(Mutex::new(Vec::with_capacity(20_000)));
    let s = seen.clone();
    let _sub = session
        .declare_subscriber(keys.joints_state())
        .callback(move |sample| {
            let t = Instant::now();
            if let Ok(m) = pb::JointState::decode(&*sample.payload().to_bytes())
                && let Some(h) = m.header
                && let Ok(mut v) = s.lock()
            {
                v.push((t, h.stamp_ns));
            }
        })
        .wait()
        .expect("subscriber");
    let ctrl = Command::new(env!("CARGO_BIN_EXE_handsync-controller"))
        .args(["--connect", &sim_listen, "--listen", &ctrl_listen])
        .args(["--status-every", "0", "--trigger", trigger])
        .env("HANDSYNC_MODELS_DIR", &models)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .spawn()
        .expect("controller");
    let mut sim = sim;
    let deadline = Instant::now() + Duration::from_secs_f64(seconds * 20.0 + 20.0);
    while sim.try_wait().expect("wait").is_none() {
        assert!(Instant::now() < deadline, "the sim did not finish");
        std::thread::sleep(Duration::from_millis(50));
    }
    kill(ctrl);
    let _ = std::fs::remove_dir_all(&models);
    let v = seen.lock().expect("samples").clone();
    let first = v.first().map_or(0, |s| s.1);
    let window: Vec<_> = v
        .into_iter()
        .filter(|s| s.1 >= first + 1_000_000_000)
        .collect();
    let (a, b) = (
        window.first().expect("states"),
        window.last().expect("states"),
    );
    let rtf = (b.1 - a.1) as f64 * 1e-9 / (b.0 - a.0).as_secs_f64();
    let mut periods: Vec<Duration> = window.windows(2).map(|w| w[1].0 - w[0].0).collect();
    (
        rtf,
        Percentiles::of(&mut periods).expect("periods"),
        window.len(),
    )
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let seconds = arg(&args, "--seconds", 6.0);
    let rounds = arg(&args, "--rounds", 3.0) as usize;
    let modes = ["state", "callback"];
    let mut results: Vec<(&str, f64, Percentiles, usize)> = Vec::new();
    for _ in 0..rounds {
        for m in modes {
            let (rtf, p, n) = run(m, seconds);
            results.push((m, rtf, p, n));
        }
    }
    println!("closed loop, cuboid, lockstep, {seconds} s simulated per run");
    println!("wall time per simulated period, per run:");
    println!("{}", Percentiles::header());
    for (m, rtf, p, _) in &results {
        println!("{}", p.row(&format!("--trigger {m}: RTF {rtf:.3}")));
    }
    for m in modes {
        let mut r: Vec<f64> = results.iter().filter(|x| x.0 == m).map(|x| x.1).collect();
        r.sort_by(f64::total_cmp);
        println!(
            "{m}: median RTF {:.3} over {} runs",
            r[r.len() / 2],
            r.len()
        );
    }
}
