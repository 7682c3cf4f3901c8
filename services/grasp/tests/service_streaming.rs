//! The streaming path of the real `handsync-grasp` binary: contact frames (two without a point,
//! so x⁽¹⁾ comes from the fingertip FK of the joint state) + joint state + object state in,
//! force-closure plans out; the contacts stop and the last plan is republished with
//! `stale = true`; one finger left in contact gives INVALID_INPUT.

mod service_support;

use std::sync::{Arc, Mutex};
use std::time::Duration;

use handsync_bus::testing::within;
use handsync_hand::Finger;
use handsync_proto::v1 as pb;
use nalgebra::Vector3;
use prost::Message;
use service_support::*;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Grasp,
    Stopped,
    OneFinger,
}

async fn next_plan(
    rx: &mut tokio::sync::mpsc::UnboundedReceiver<pb::GraspPlan>,
    limit: Duration,
    what: &str,
    mut pred: impl FnMut(&pb::GraspPlan) -> bool,
) -> pb::GraspPlan {
    within(limit, async {
        loop {
            let p = rx.recv().await.expect("plan channel open");
            if pred(&p) {
                return p;
            }
        }
    })
    .await
    .unwrap_or_else(|_| panic!("no plan {what} within {limit:?}"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn plans_stream_then_go_stale_when_contacts_stop() {
    let mut svc = start(&[]).await;
    let keys = keys();
    let tips = fingertips();
    let centroid = centroid();
    let (_plans, mut rx) = plan_channel(&svc.session).await;

    // the sensors: 60 Hz joint state, object state and contacts, as the phase says
    let phase = Arc::new(Mutex::new(Phase::Grasp));
    let session = svc.session.clone();
    let ph = phase.clone();
    let publisher = tokio::spawn(async move {
        let mut tick = tokio::time::interval(Duration::from_millis(16));
        loop {
            tick.tick().await;
            let phase = *ph.lock().unwrap();
            let js = pb::JointState {
                position: joint_positions().to_vec(),
                velocity: vec![0.0; 16],
                ..Default::default()
            };
            let _ = session.put(keys.joints_state(), js.encode_to_vec()).await;
            let obj = pb::ObjectState {
                position: Some(vec3(&centroid)),
                frame: "palm".into(),
                ..Default::default()
            };
            let _ = session.put(keys.object_state(), obj.encode_to_vec()).await;
            let msgs: Vec<pb::ContactFrame> = match phase {
                Phase::Stopped => vec![],
                Phase::Grasp => USED
                    .iter()
                    .map(|(f, pf)| {
                        let p = tips[f.index()];
                        // thumb and index without a point: the service uses FK
                        let point = (*pf == pb::Finger::Middle).then_some(p);
                        contact(*pf, point, centroid - p)
                    })
                    .collect(),
                Phase::OneFinger => {
                    let p = tips[Finger::Thumb.index()];
                    let mut gone = contact(pb::Finger::Index, None, Vector3::x());
                    gone.status = pb::ContactStatus::NoContact as i32;
                    gone.normal = None;
                    vec![contact(pb::Finger::Thumb, Some(p), centroid - p), gone]
                }
            };
            for m in msgs {
                let f = pb::Finger::try_from(m.finger).unwrap();
                let _ = session.put(keys.contact(f), m.encode_to_vec()).await;
            }
        }
    });

    // 1. force-closure plans over the three fingers, x1 from FK
    let plan = next_plan(
        &mut rx,
        Duration::from_secs(10),
        "with force closure",
        |p| p.status == pb::GraspStatus::ForceClosure as i32 && !p.stale,
    )
    .await;
    let eta = check_constraints(&plan);
    assert_eq!(
        dense(&plan.grasp_matrix).shape(),
        (3, 9),
        "planar, 3 contacts"
    );
    let mut seen: Vec<i32> = plan.fingers.iter().map(|f| f.finger).collect();
    seen.sort();
    assert_eq!(
        seen,
        vec![
            pb::Finger::Index as i32,
            pb::Finger::Middle as i32,
            pb::Finger::Thumb as i32
        ]
    );
    for fp in &plan.fingers {
        let f = USED
            .iter()
            .find(|(_, pf)| *pf as i32 == fp.finger)
            .unwrap()
            .0;
        assert!(
            (vector(&fp.x1) - tips[f.index()]).norm() < 1e-12,
            "x1 of {f:?}"
        );
        assert!(fp.coupled);
    }
    assert!(plan.header.as_ref().is_some_and(|h| h.source == "grasp/0"));

    // 2. contacts stop: the last plan comes back flagged stale, repeatedly
    *phase.lock().unwrap() = Phase::Stopped;
    let stale = next_plan(&mut rx, Duration::from_secs(3), "flagged stale", |p| {
        p.stale
    })
    .await;
    assert_eq!(stale.status, pb::GraspStatus::ForceClosure as i32);
    assert!((stale.eta - eta).abs() < 1e-9);
    assert_eq!(stale.fingers.len(), 3);
    check_constraints(&stale);
    next_plan(&mut rx, Duration::from_secs(1), "stale again", |p| p.stale).await;

    // 3. one finger in contact: no grasp, INVALID_INPUT saying so
    *phase.lock().unwrap() = Phase::OneFinger;
    let invalid = next_plan(&mut rx, Duration::from_secs(3), "INVALID_INPUT", |p| {
        !p.stale && p.status == pb::GraspStatus::InvalidInput as i32
    })
    .await;
    assert!(
        invalid.message.contains("at least 2"),
        "{}",
        invalid.message
    );
    assert!(invalid.message.contains("thumb"), "{}", invalid.message);
    assert!(invalid.fingers.is_empty());

    publisher.abort();
    let status = terminate(&mut svc).await;
    assert!(status.success(), "exit status {status}");
}
