//! `handsync-grasp --clock sim`: the re-solve rate runs on the inputs' simulation-clock
//! stamps, not on the wall clock. The test's "simulation" runs at a fifth of real time (1 ms
//! of simulated time per 5 ms of wall time, as a loaded machine runs a lockstep sim): the plans
//! come once per 1/60 s of simulated time, stamped on the sim clock (on the wall clock they
//! would come five times as often per simulated second). Inputs stamped on the wall clock are
//! refused.

mod service_support;

use std::time::Duration;

use handsync_bus::testing::within;
use handsync_proto::v1 as pb;
use prost::Message;
use service_support::*;

/// Simulated time per published input set (ns), one set every [`WALL_STEP`].
const SIM_STEP_NS: u64 = 1_000_000;
const WALL_STEP: Duration = Duration::from_millis(5);

fn stamped(stamp_ns: u64, clock: pb::Clock) -> Option<pb::Header> {
    Some(pb::Header {
        stamp_ns,
        clock: clock as i32,
        ..Default::default()
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plans_come_once_per_period_of_simulated_time() {
    let mut svc = start(&["--clock", "sim"]).await;
    let keys = keys();
    let tips = fingertips();
    let centroid = centroid();
    let (_plans, mut rx) = plan_channel(&svc.session).await;

    let session = svc.session.clone();
    let publisher = tokio::spawn(async move {
        let mut tick = tokio::time::interval(WALL_STEP);
        for k in 1u64.. {
            tick.tick().await;
            let h = stamped(k * SIM_STEP_NS, pb::Clock::Sim);
            let js = pb::JointState {
                header: h.clone(),
                position: joint_positions().to_vec(),
                velocity: vec![0.0; 16],
                ..Default::default()
            };
            let _ = session.put(keys.joints_state(), js.encode_to_vec()).await;
            let obj = pb::ObjectState {
                header: h.clone(),
                position: Some(vec3(&centroid)),
                frame: "palm".into(),
                ..Default::default()
            };
            let _ = session.put(keys.object_state(), obj.encode_to_vec()).await;
            for (f, pf) in USED {
                let p = tips[f.index()];
                let mut m = contact(pf, Some(p), centroid - p);
                // every tenth set of contacts on the wall clock: refused, not used
                m.header = if k % 10 == 0 {
                    stamped(handsync_bus::wall_clock_ns(), pb::Clock::Wall)
                } else {
                    h.clone()
                };
                let _ = session.put(keys.contact(pf), m.encode_to_vec()).await;
            }
        }
    });

    // 30 plans in force closure: on the wall clock, 0.5 s; here 0.5 s of simulated time,
    // 2.5 s of wall time.
    let stamps = within(Duration::from_secs(20), async {
        let mut stamps = Vec::new();
        while stamps.len() < 30 {
            let p = rx.recv().await.expect("plan channel open");
            if p.status == pb::GraspStatus::ForceClosure as i32 && !p.stale {
                let h = p.header.expect("plan header");
                assert_eq!(
                    h.clock,
                    pb::Clock::Sim as i32,
                    "plan stamped on the sim clock"
                );
                stamps.push(h.stamp_ns);
            }
        }
        stamps
    })
    .await
    .expect("30 force-closure plans within 20 s");
    publisher.abort();

    let period_ns = 1e9 / 60.0;
    for w in stamps.windows(2) {
        let gap = (w[1] - w[0]) as f64;
        // at least a period of simulated time apart, and on the first input after it (a few
        // input steps late at most, when a refused wall-clock contact set falls there)
        assert!(
            gap >= period_ns && gap <= period_ns + 4.0 * SIM_STEP_NS as f64,
            "plans {} ns apart in simulated time; stamps {stamps:?}",
            gap
        );
    }
    let status = terminate(&mut svc).await;
    assert!(status.success(), "exit status {status}");
}
