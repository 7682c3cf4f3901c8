//! Malformed `grasp/solve` queries are answered with INVALID_INPUT and a message saying why;
//! the service keeps answering good queries afterwards (nothing panicked).

mod service_support;

use handsync_grasp::ContactFrame;
use handsync_proto::v1 as pb;
use nalgebra::Vector3;
use service_support::*;

fn good() -> pb::GraspProblem {
    let contacts = (0..3)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / 3.0;
            let p = Vector3::new(a.cos(), a.sin(), 0.0) * 0.04;
            contact_message(
                &ContactFrame::from_normal_in_plane(p, -p, Vector3::z()).unwrap(),
                pb::Finger::Index,
            )
        })
        .collect();
    pb::GraspProblem {
        contacts,
        object_com: Some(pb::Vec3::default()),
        nominal_friction: 0.5,
        ..Default::default()
    }
}

fn expect_invalid(plan: &pb::GraspPlan, needle: &str) {
    assert_eq!(
        plan.status,
        pb::GraspStatus::InvalidInput as i32,
        "{}",
        plan.message
    );
    assert!(
        plan.message.contains(needle),
        "message {:?} should mention {needle:?}",
        plan.message
    );
    assert!(plan.fingers.is_empty());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_queries_get_invalid_input_with_a_reason() {
    let svc = start(&[]).await;
    let s = &svc.session;
    // the service is up once a good query is answered
    assert_eq!(
        query(s, query_problem(&good())).await.status,
        pb::GraspStatus::ForceClosure as i32
    );

    expect_invalid(&query(s, vec![0xff, 0xff, 0xff, 0xff]).await, "decode");
    expect_invalid(&query(s, Vec::new()).await, "empty query");

    let mut p = good();
    p.contacts.truncate(1);
    expect_invalid(&query(s, query_problem(&p)).await, "at least 2");

    let mut p = good();
    p.contacts[1].normal = Some(pb::Vec3 {
        x: f64::NAN,
        y: 0.0,
        z: 0.0,
    });
    expect_invalid(&query(s, query_problem(&p)).await, "not finite");

    let mut p = good();
    p.contacts[2].point = p.contacts[0].point;
    expect_invalid(&query(s, query_problem(&p)).await, "coincide");

    let mut p = good();
    p.contacts[0].tangent = Some(pb::Vec3 {
        x: 0.0,
        y: 0.0,
        z: 1.0,
    });
    expect_invalid(&query(s, query_problem(&p)).await, "contact frame");

    let mut p = good();
    p.object_com = None;
    expect_invalid(&query(s, query_problem(&p)).await, "object_com");

    let mut p = good();
    p.nominal_friction = 0.05;
    p.normal_error_rad = 0.2;
    expect_invalid(&query(s, query_problem(&p)).await, "friction");

    let mut p = good();
    p.contacts[0].status = pb::ContactStatus::NoContact as i32;
    expect_invalid(&query(s, query_problem(&p)).await, "NO_CONTACT");

    // still alive and correct
    let plan = query(s, query_problem(&good())).await;
    check_constraints(&plan);
}
