//! The grasp pipeline across the real service binaries on an isolated loopback bus:
//! handsync-sim (lockstep, cuboid) → handsync-tactile (contact normals estimated from the
//! sim's SYNTHETIC BioTac frames, Eq. 28) → handsync-grasp (force-closure LP of Eq. 15,
//! attractors of Eq. 16) → handsync-controller (coupled DS + MRAC), which starts with its
//! built-in approach and then applies the grasp service's FORCE_CLOSURE plans.
//!
//! Checks: force-closure plans are planned from the tactile service's contact frames, with the
//! thumb opposing at least two fingers; the controller applies them; the cuboid, released by
//! the sim 3 simulated seconds after the first command, is still in the hand at the end
//! (moved less than 3 cm) with at least two fingertips on it (ground-truth contacts). Where
//! the thumb is at the end is printed, not asserted: with the release binaries it stays on
//! the cuboid; with the debug binaries (grasp plans ≈ 4× as often per simulated second) it
//! lost its contact ≈ 0.3 s after the release while index, middle and ring held the cuboid.
//!
//! The service binaries are looked up beside `handsync` (`cargo test --workspace` builds them
//! all) or in `HANDSYNC_BIN_DIR`; without them the test says SKIPPED.

mod support;
use support::{endpoint, linked, service};

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::Duration;

use handsync_bus::testing::{ServiceProcess, listening_peer, within};
use handsync_bus::{Node, NodeOptions};
use handsync_proto::v1 as pb;
use tokio::io::AsyncReadExt;

const SIM_SECONDS: f64 = 8.0;

fn spawn(bin: &Path, listen: &str, connect: &[&str], args: &[&str]) -> ServiceProcess {
    ServiceProcess::spawn(
        linked(bin, listen, connect, args)
            // "grasp plan applied" is a debug line of the controller.
            .env("RUST_LOG", "info,handsync_controller=debug")
            .stdout(Stdio::null())
            .stderr(Stdio::piped()),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// SIGTERM, then what the service wrote to stderr until it exited (every wait bounded).
async fn stop(mut service: ServiceProcess) -> String {
    handsync_bus::testing::sigterm(service.child());
    let mut err = String::new();
    if let Some(mut e) = service.child().stderr.take() {
        let _ = within(Duration::from_secs(10), e.read_to_string(&mut err)).await;
    }
    let _ = within(Duration::from_secs(5), service.child().wait()).await;
    err
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tactile_normals_feed_force_closure_plans_the_controller_holds_the_cuboid_with() {
    let bins: Option<Vec<PathBuf>> = ["sim", "tactile", "grasp", "controller"]
        .iter()
        .map(|n| service(n))
        .collect();
    let Some(bins) = bins else {
        eprintln!("SKIPPED: the service binaries are not built (cargo build --workspace --bins)");
        return;
    };
    let (session, observer) = listening_peer().await.expect("observer peer");
    let (s, t, g, c) = (endpoint(), endpoint(), endpoint(), endpoint());
    let node = Node::with_session(
        session,
        "left",
        "observer",
        "pipeline",
        NodeOptions::default(),
    )
    .await
    .unwrap();
    let keys = node.keys().clone();
    let (_p, mut plans) = node
        .subscribe_channel::<pb::GraspPlan>(&keys.grasp_plan(), 65536)
        .await
        .unwrap();
    let (_o, mut objects) = node
        .subscribe_channel::<pb::ObjectState>(&keys.object_state(), 65536)
        .await
        .unwrap();
    let (_d, mut truth) = node
        .subscribe_channel::<pb::ContactFrame>(&keys.debug_contact_all(), 65536)
        .await
        .unwrap();
    let controller = spawn(
        &bins[3],
        &c,
        &[&s, &g, &observer],
        &["--status-every", "0", "--stale-periods", "5000"],
    );
    // Lockstep runs the sim slower than real time on a loaded machine (debug builds): a
    // tactile frame every 1/60 simulated s can be far more than the grasp service's default
    // 5/60 s of wall clock apart. Wall-clock staleness is not what this test is about.
    let grasp = spawn(
        &bins[2],
        &g,
        &[&s, &t, &c, &observer],
        &["--stale-periods", "120"],
    );
    let tactile = spawn(&bins[1], &t, &[&s, &g, &observer], &[]);
    // Give the services a moment to link before the lockstep sim starts stepping.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let mut sim = ServiceProcess::spawn(
        linked(&bins[0], &s, &[&observer, &t, &g, &c], &[])
            .args(["--stepping", "lockstep", "--scene", "cuboid"])
            .args(["--lockstep-timeout-ms", "1000"])
            .args(["--duration", &SIM_SECONDS.to_string()])
            .env("RUST_LOG", "warn"),
    )
    .expect("spawn handsync-sim");
    let status = within(Duration::from_secs(180), sim.child().wait())
        .await
        .expect("sim finishes its simulated seconds")
        .unwrap();
    assert!(status.success());
    let ctrl_log = stop(controller).await;
    let grasp_log = stop(grasp).await;
    let tactile_log = stop(tactile).await;

    let mut force_closure = 0;
    let mut opposed = 0;
    let mut statuses = std::collections::BTreeMap::new();
    let mut examples = std::collections::BTreeMap::new();
    while let Ok((_, p)) = plans.try_recv() {
        *statuses.entry(p.status).or_insert(0) += 1;
        let t = p.header.as_ref().map_or(0, |h| h.stamp_ns);
        examples
            .entry(p.status)
            .or_insert_with(Vec::new)
            .push((t, p.message.clone()));
        if p.status == pb::GraspStatus::ForceClosure as i32 {
            force_closure += 1;
            let thumb = p
                .fingers
                .iter()
                .any(|f| f.finger == pb::Finger::Thumb as i32);
            if thumb && p.fingers.len() >= 3 && p.eta > 0.0 {
                opposed += 1;
            }
        }
    }
    eprintln!("grasp plans by status: {statuses:?}");
    for (status, list) in &examples {
        for (t, m) in list.iter().step_by(list.len().div_ceil(4).max(1)) {
            eprintln!("  status {status} at {t}: {m}");
        }
    }
    let applied = ctrl_log.matches("grasp plan applied").count();
    eprintln!("controller applied {applied} grasp plans");
    assert!(
        opposed > 0,
        "force-closure plans with the thumb opposing ≥ 2 fingers: {force_closure} force closure \
         in all\ngrasp log:\n{grasp_log}\ntactile log:\n{tactile_log}"
    );
    assert!(
        applied > 0,
        "the controller applied grasp plans\ncontroller log:\n{ctrl_log}"
    );
    let mut first = None;
    let mut last = None;
    while let Ok((_, o)) = objects.try_recv() {
        let p = o.position.unwrap_or_default();
        first.get_or_insert(p);
        last = Some((o.header.map(|h| h.stamp_ns).unwrap_or(0), p));
    }
    let (first, (t_end, last)) = (first.expect("object states"), last.unwrap());
    let moved =
        ((last.x - first.x).powi(2) + (last.y - first.y).powi(2) + (last.z - first.z).powi(2))
            .sqrt();
    eprintln!(
        "object at {:.1} s: moved {:.1} mm from its start",
        t_end as f64 * 1e-9,
        moved * 1e3
    );
    assert!(moved < 0.03, "object held in the hand: moved {moved} m");
    let mut touching = std::collections::BTreeMap::new();
    let mut thumb_changes = Vec::new();
    while let Ok((_, f)) = truth.try_recv() {
        let on = f.status == pb::ContactStatus::InContact as i32;
        if f.finger == pb::Finger::Thumb as i32 && touching.get(&f.finger) != Some(&on) {
            thumb_changes.push((f.header.map_or(0, |h| h.stamp_ns) as f64 * 1e-9, on));
        }
        touching.insert(f.finger, on);
    }
    eprintln!("thumb on the object (sim s, in contact): {thumb_changes:.2?}");
    eprintln!("last ground-truth contact per finger: {touching:?}");
    assert!(
        touching.values().filter(|v| **v).count() >= 2,
        "at least two fingertips on the object at the end: {touching:?}"
    );
}
