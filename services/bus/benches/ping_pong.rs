//! Joint-state ping-pong round trips: zenoh in one process, zenoh across two processes, and a
//! raw TCP loopback ping-pong measured in the same run (the floor on this machine).
//!
//!     cargo bench -p handsync-bus [-- --count 5000]
//!
//! Every zenoh leg uses what services use: an isolated loopback peer pair, express real-time
//! publishers, a prost-encoded JointState (16 q, q̇, τ) as payload.

use handsync_bus::Percentiles;
use handsync_bus::testing::{connected_peer, listening_peer};
use handsync_proto::{Header, JointState};
use prost::Message;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::time::{Duration, Instant};
use zenoh::Wait;
use zenoh::qos::{CongestionControl, Priority};

const PING: &str = "handsync/bench/bus/ping";
const PONG: &str = "handsync/bench/bus/pong";

fn payload(seq: u64) -> Vec<u8> {
    JointState {
        header: Some(Header {
            sequence: seq,
            stamp_ns: 1,
            source: "bench".into(),
            clock: 1,
        }),
        position: vec![0.1; 16],
        velocity: vec![0.2; 16],
        measured_torque: vec![0.3; 16],
        wrist_angle: 0.0,
    }
    .encode_to_vec()
}

fn raw_tcp(count: usize, warmup: usize) -> Percentiles {
    let size = payload(1).len();
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let addr = listener.local_addr().expect("addr");
    let echo = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().expect("accept");
        s.set_nodelay(true).ok();
        let mut buf = vec![0u8; size];
        while s.read_exact(&mut buf).is_ok() {
            if s.write_all(&buf).is_err() {
                break;
            }
        }
    });
    let mut c = TcpStream::connect(addr).expect("connect");
    c.set_nodelay(true).ok();
    let mut buf = vec![0u8; size];
    let mut rtts = Vec::with_capacity(count);
    // A fixed-size frame (the sequence number's varint would change the length).
    let p = payload(1);
    for i in 0..count + warmup {
        let t = Instant::now();
        c.write_all(&p).expect("write");
        c.read_exact(&mut buf).expect("read");
        if i >= warmup {
            rtts.push(t.elapsed());
        }
    }
    drop(c);
    echo.join().ok();
    Percentiles::of(&mut rtts).expect("samples")
}

fn declare_pong(session: &zenoh::Session) -> (zenoh::pubsub::Subscriber<()>, ()) {
    let publisher = session
        .declare_publisher(PONG)
        .priority(Priority::RealTime)
        .congestion_control(CongestionControl::Block)
        .express(true)
        .wait()
        .expect("pong publisher");
    let sub = session
        .declare_subscriber(PING)
        .callback(move |s| {
            let _ = publisher.put(s.payload().clone()).wait();
        })
        .wait()
        .expect("pong subscriber");
    (sub, ())
}

fn ping(session: &zenoh::Session, count: usize, warmup: usize) -> Percentiles {
    let publisher = session
        .declare_publisher(PING)
        .priority(Priority::RealTime)
        .congestion_control(CongestionControl::Block)
        .express(true)
        .wait()
        .expect("ping publisher");
    let sub = session
        .declare_subscriber(PONG)
        .wait()
        .expect("ping subscriber");
    // Discovery: probe until an echo comes back (bounded).
    let t0 = Instant::now();
    loop {
        publisher.put(payload(0)).wait().expect("put");
        if sub
            .recv_timeout(Duration::from_millis(50))
            .ok()
            .flatten()
            .is_some()
        {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "no pong within 20 s"
        );
    }
    while sub.try_recv().ok().flatten().is_some() {}
    let mut rtts = Vec::with_capacity(count);
    for i in 0..count + warmup {
        let t = Instant::now();
        publisher.put(payload(i as u64 + 1)).wait().expect("put");
        sub.recv_timeout(Duration::from_secs(5))
            .ok()
            .flatten()
            .expect("pong within 5 s");
        if i >= warmup {
            rtts.push(t.elapsed());
        }
    }
    Percentiles::of(&mut rtts).expect("samples")
}

fn arg(name: &str) -> Option<String> {
    let a: Vec<String> = std::env::args().collect();
    a.iter()
        .position(|x| x == name)
        .and_then(|i| a.get(i + 1).cloned())
}

fn main() {
    // Child mode: the pong side of the two-process leg.
    if let Some(endpoint) = arg("--pong-child") {
        let rt = tokio::runtime::Runtime::new().expect("runtime");
        let session = rt
            .block_on(connected_peer(&endpoint))
            .expect("child session");
        let _pong = declare_pong(&session);
        let mut line = String::new();
        let _ = std::io::stdin().read_line(&mut line); // parent closes stdin when done
        return;
    }
    let count: usize = arg("--count").and_then(|c| c.parse().ok()).unwrap_or(5000);
    let warmup = count / 10;
    let rt = tokio::runtime::Runtime::new().expect("runtime");

    let tcp = raw_tcp(count, warmup);

    let (a, endpoint) = rt.block_on(listening_peer()).expect("peer");
    let b = rt.block_on(connected_peer(&endpoint)).expect("peer");
    let _pong = declare_pong(&b);
    let in_process = ping(&a, count, warmup);
    drop(_pong);
    rt.block_on(async {
        let _ = b.close().await;
        let _ = a.close().await;
    });

    let (a, endpoint) = rt.block_on(listening_peer()).expect("peer");
    let mut child = std::process::Command::new(std::env::current_exe().expect("exe"))
        .args(["--pong-child", &endpoint])
        .stdin(std::process::Stdio::piped())
        .spawn()
        .expect("child");
    let two_process = ping(&a, count, warmup);
    drop(child.stdin.take());
    let _ = child.wait();
    rt.block_on(async {
        let _ = a.close().await;
    });

    println!(
        "joint-state ping-pong round trip, {} B payload, {count} round trips each",
        payload(1).len()
    );
    println!("{}   ratio p50 / p99 vs raw TCP", Percentiles::header());
    for (name, p) in [
        ("raw TCP loopback (floor)", tcp),
        ("zenoh, two sessions in one process", in_process),
        ("zenoh, two processes", two_process),
    ] {
        println!(
            "{}   {:>5.2}x / {:>5.2}x",
            p.row(name),
            p.p50 / tcp.p50,
            p.p99 / tcp.p99
        );
    }
}
