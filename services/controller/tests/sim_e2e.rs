//! End to end with the simulated plant: handsync-sim (lockstep, cuboid scene) + the real
//! handsync-controller (built-in approach, no grasp plan) on an isolated loopback bus. After
//! the simulated seconds every finger has travelled towards the object and touches it
//! (ground-truth contacts), the fingers stay synchronised (small spread of α) and the object
//! has not dropped.
//!
//! The sim binary is looked up next to this test's target dir (`<target>/debug/handsync-sim`,
//! or HANDSYNC_SIM_BIN); it links MuJoCo, which this crate must not, so it is built by its own
//! crate (`cargo build -p handsync-sim`). Without it the test says so and is skipped.

use std::collections::HashMap;
use std::path::PathBuf;
use std::time::Duration;

use handsync_bus::testing::{
    ServiceProcess, connected_peer_when_listening, free_port, listening_peer, within,
};
use handsync_bus::{Node, NodeOptions};
use handsync_proto::v1 as pb;

fn sim_binary() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("HANDSYNC_SIM_BIN") {
        return Some(PathBuf::from(p));
    }
    // <target>/debug/deps/sim_e2e-… → <target>/debug/handsync-sim
    let exe = std::env::current_exe().ok()?;
    let p = exe.parent()?.parent()?.join("handsync-sim");
    p.exists().then_some(p)
}

const SIM_SECONDS: f64 = 8.0;

// Zero adaptive gains at start (the paper's Section VII-A1), adaptation rate Λ of
// `AdaptationParams::default()`.

/// z^c at which the approach's synchrony is checked (half way from the start, α = 1).
const MID_APPROACH_Z: f64 = 0.6;
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sim_and_controller_grasp_the_cuboid_in_sync() {
    let Some(sim_bin) = sim_binary() else {
        eprintln!(
            "SKIPPED: handsync-sim not built (cargo build -p handsync-sim) and HANDSYNC_SIM_BIN unset"
        );
        return;
    };
    // Peers do not route for each other: everyone links to everyone (observer, sim, controller).
    let (session, observer) = listening_peer().await.expect("observer peer");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let mut sim = ServiceProcess::spawn(
        ServiceProcess::command(&sim_bin)
            .args(["--listen", &endpoint, "--connect", &observer])
            .args(["--stepping", "lockstep", "--scene", "cuboid"])
            // Wait for every answer (up to 1 s) so the run is deterministic however loaded the
            // machine is: a timeout would hold the previous command for a period.
            .args(["--lockstep-timeout-ms", "1000"])
            .args(["--duration", &SIM_SECONDS.to_string()])
            .env("RUST_LOG", "warn"),
    )
    .expect("spawn handsync-sim");
    let node = Node::with_session(session, "left", "observer", "test", NodeOptions::default())
        .await
        .unwrap();
    let keys = node.keys().clone();
    let (_o, mut objects) = node
        .subscribe_channel::<pb::ObjectState>(&keys.object_state(), 8192)
        .await
        .unwrap();
    let (_c, mut contacts) = node
        .subscribe_channel::<pb::ContactFrame>(&keys.debug_contact_all(), 8192)
        .await
        .unwrap();
    let models = std::env::temp_dir().join(format!("handsync-ctrl-e2e-{}", std::process::id()));
    let listen = format!("tcp/127.0.0.1:{}", free_port().unwrap());
    let mut ctrl = ServiceProcess::spawn(
        ServiceProcess::command(env!("CARGO_BIN_EXE_handsync-controller"))
            .args(["--connect", &endpoint, "--listen", &listen])
            .args(["--status-every", "0"])
            // Lockstep: the sim waits for every answer (below), so wall-clock staleness is not what
            // this test is about; a loaded machine can take longer than 100 ms for a step.
            .args(["--stale-periods", "5000"])
            .env("HANDSYNC_MODELS_DIR", &models)
            .env("RUST_LOG", "warn"),
    )
    .expect("spawn handsync-controller");
    // A second observer session linked straight to the controller, for its telemetry.
    let ctrl_session = connected_peer_when_listening(&listen, Duration::from_secs(10))
        .await
        .expect("controller reachable");
    let ctrl_node = Node::with_session(
        ctrl_session,
        "left",
        "observer",
        "ctrl",
        NodeOptions::default(),
    )
    .await
    .unwrap();
    let (_t, mut telemetry) = ctrl_node
        .subscribe_channel::<pb::ControllerTelemetry>(&keys.controller_telemetry(), 8192)
        .await
        .unwrap();
    let status = within(Duration::from_secs(60), sim.child().wait())
        .await
        .expect("sim finishes its simulated seconds")
        .unwrap();
    assert!(status.success());
    let _ = ctrl.terminate(Duration::from_secs(5)).await;
    let _ = std::fs::remove_dir_all(&models);

    let mut last_active = None;
    let mut mid_approach = None;
    let mut modes = HashMap::new();
    while let Ok((_, t)) = telemetry.try_recv() {
        *modes.entry(t.mode).or_insert(0) += 1;
        if t.mode == pb::ControlMode::Active as i32 {
            if mid_approach.is_none() && t.z_coupling < MID_APPROACH_Z {
                mid_approach = Some(t.clone());
            }
            last_active = Some(t);
        }
    }
    let spread_of = |t: &pb::ControllerTelemetry| {
        let a: Vec<f64> = t.fingers.iter().map(|f| f.alpha).collect();
        a.iter().cloned().fold(f64::MIN, f64::max) - a.iter().cloned().fold(f64::MAX, f64::min)
    };
    eprintln!("telemetry samples per mode: {modes:?}");
    // Synchronised while they travel: the α spread half way (z^c first below
    // MID_APPROACH_Z, before any contact). At the end the fingers rest on the object where
    // its faces stop them, which says nothing about synchrony.
    let mid = mid_approach.expect("the approach got half way");
    let spread = spread_of(&mid);
    let t = last_active.expect("ACTIVE telemetry seen");
    let alphas: Vec<f64> = t.fingers.iter().map(|f| f.alpha).collect();
    eprintln!(
        "α spread {spread:.3} at z^c {:.3}; final α {alphas:?} (spread {:.3}), z^c {:.3}",
        mid.z_coupling,
        spread_of(&t),
        t.z_coupling
    );
    assert!(
        alphas.iter().all(|a| *a < 0.8),
        "every finger travelled towards the object: {alphas:?}"
    );
    assert!(
        spread < 0.05,
        "fingers synchronised: spread of α {spread} half way"
    );
    let mut first_z = None;
    let mut last_z = 0.0;
    while let Ok((_, o)) = objects.try_recv() {
        let z = o.position.map(|p| p.z).unwrap_or(0.0);
        first_z.get_or_insert(z);
        last_z = z;
    }
    let first_z = first_z.expect("object states seen");
    assert!(
        (last_z - first_z).abs() < 0.02,
        "object held: z {first_z:.4} → {last_z:.4} m"
    );
    let mut touching: HashMap<i32, bool> = HashMap::new();
    while let Ok((_, c)) = contacts.try_recv() {
        let in_contact = c.status == pb::ContactStatus::InContact as i32;
        touching.insert(c.finger, in_contact);
    }
    eprintln!("last contact per finger: {touching:?}");
    assert!(
        touching.values().filter(|v| **v).count() >= 3,
        "fingers in contact at the end: {touching:?}"
    );
}
