//! Shared helpers of the service tests: the real `handsync-grasp` binary on an isolated
//! loopback bus, queries, and an independent check of a returned plan's LP constraints.
#![allow(dead_code)]

use std::process::ExitStatus;
use std::time::Duration;

use handsync_bus::testing::{DEFAULT_WAIT, ServiceProcess, listening_peer, within};
use handsync_bus::zenoh;
use handsync_grasp::ContactFrame;
use handsync_hand::{Finger, HandModel};
use handsync_proto::v1 as pb;
use nalgebra::{DMatrix, DVector, SVector, Vector3};
use prost::Message;

/// Constraint tolerance (clarabel's tolerances are 1e-8).
pub const TOL: f64 = 1e-6;

/// The service under test and the test's own session on the same loopback bus.
pub struct Service {
    pub process: ServiceProcess,
    pub session: zenoh::Session,
}

/// Starts the binary connected to a fresh listening peer, once its liveliness token is up.
pub async fn start(extra: &[&str]) -> Service {
    let (session, endpoint) = listening_peer().await.expect("loopback peer");
    let mut process = ServiceProcess::spawn(
        ServiceProcess::command(env!("CARGO_BIN_EXE_handsync-grasp"))
            .args(["--hand", "left", "--connect", &endpoint])
            .args(extra)
            .env("RUST_LOG", "warn"),
    )
    .expect("spawning handsync-grasp");
    process
        .wait_alive(&session, &keys(), "grasp", "0", DEFAULT_WAIT)
        .await
        .expect("handsync-grasp alive");
    Service { process, session }
}

pub fn keys() -> handsync_bus::Keys {
    handsync_bus::Keys::new("left").unwrap()
}

/// One query on `grasp/solve`; `None` when no reply came within `limit`.
pub async fn try_query(
    session: &zenoh::Session,
    payload: Vec<u8>,
    limit: Duration,
) -> Option<pb::GraspPlan> {
    let replies = session
        .get(keys().grasp_solve())
        .payload(payload)
        .timeout(limit)
        .await
        .ok()?;
    let reply = within(limit + Duration::from_millis(200), replies.recv_async())
        .await
        .ok()?
        .ok()?;
    let sample = reply.result().ok()?;
    handsync_bus::decode::<pb::GraspPlan>(&sample.payload().to_bytes()).ok()
}

/// Queries until the service answers (it may still be starting), at most [`DEFAULT_WAIT`].
pub async fn query(session: &zenoh::Session, payload: Vec<u8>) -> pb::GraspPlan {
    let t0 = std::time::Instant::now();
    loop {
        if let Some(plan) = try_query(session, payload.clone(), Duration::from_millis(500)).await {
            return plan;
        }
        assert!(t0.elapsed() < DEFAULT_WAIT, "no reply on grasp/solve");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

pub fn query_problem(p: &pb::GraspProblem) -> Vec<u8> {
    p.encode_to_vec()
}

/// The fingers of the streaming tests' three-finger grasp.
pub const USED: [(Finger, pb::Finger); 3] = [
    (Finger::Thumb, pb::Finger::Thumb),
    (Finger::Index, pb::Finger::Index),
    (Finger::Middle, pb::Finger::Middle),
];

/// The centroid of the [`USED`] fingertips of [`joint_positions`].
pub fn centroid() -> Vector3<f64> {
    let tips = fingertips();
    USED.iter()
        .map(|(f, _)| tips[f.index()])
        .sum::<Vector3<f64>>()
        / USED.len() as f64
}

/// Every grasp plan the service publishes, decoded, on a channel (while the subscriber lives).
pub async fn plan_channel(
    session: &zenoh::Session,
) -> (
    zenoh::pubsub::Subscriber<()>,
    tokio::sync::mpsc::UnboundedReceiver<pb::GraspPlan>,
) {
    let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
    let sub = session
        .declare_subscriber(keys().grasp_plan())
        .callback(move |s| {
            if let Ok(p) = handsync_bus::decode::<pb::GraspPlan>(&s.payload().to_bytes()) {
                let _ = tx.send(p);
            }
        })
        .await
        .expect("plan subscriber");
    (sub, rx)
}

/// A mild closing pose of the hand (rad, synthetic).
pub fn joint_positions() -> [f64; 16] {
    let mut q = [0.0; 16];
    // a mild closing pose (rad), synthetic
    for f in 0..3 {
        q[4 * f + 1] = 0.5;
        q[4 * f + 2] = 0.4;
    }
    q[12] = 1.0;
    q[13] = 0.3;
    q
}

/// The fingertips of [`joint_positions`] by FK.
pub fn fingertips() -> [Vector3<f64>; 4] {
    let hand = HandModel::allegro_left();
    let q = SVector::<f64, 16>::from(joint_positions());
    Finger::ALL.map(|f| hand.fingertip_position(f, &HandModel::finger_joints(&q, f)))
}

/// A contact message of `finger` (a point only when given).
pub fn contact(
    finger: pb::Finger,
    point: Option<Vector3<f64>>,
    normal: Vector3<f64>,
) -> pb::ContactFrame {
    pb::ContactFrame {
        finger: finger as i32,
        status: pb::ContactStatus::InContact as i32,
        point: point.as_ref().map(vec3),
        normal: Some(vec3(&normal)),
        frame: "palm".into(),
        ..Default::default()
    }
}

pub fn vec3(v: &Vector3<f64>) -> pb::Vec3 {
    v.into()
}

pub fn vector(v: &Option<pb::Vec3>) -> Vector3<f64> {
    v.as_ref()
        .and_then(pb::Vec3::vector)
        .expect("finite vector present")
}

/// A library contact frame as the proto message a sensor would publish (full frame).
pub fn contact_message(c: &ContactFrame, finger: pb::Finger) -> pb::ContactFrame {
    pb::ContactFrame {
        finger: finger as i32,
        status: pb::ContactStatus::InContact as i32,
        point: Some(vec3(&c.position())),
        normal: Some(vec3(&c.normal())),
        tangent: Some(vec3(&c.tangent())),
        bitangent: Some(vec3(&c.other_tangent())),
        frame: "palm".into(),
        ..Default::default()
    }
}

pub fn dense(m: &Option<pb::Matrix>) -> DMatrix<f64> {
    let m = m.as_ref().expect("matrix present");
    assert_eq!(m.data.len(), (m.rows * m.cols) as usize, "matrix size");
    DMatrix::from_row_slice(m.rows as usize, m.cols as usize, &m.data)
}

/// Checks every constraint of Eq. 15 on the plan's λ with the plan's own G and F:
/// Gλ ≈ 0, Fλ ≥ η 1, η > 0, eλ ≤ n_f. Returns η.
pub fn check_constraints(plan: &pb::GraspPlan) -> f64 {
    assert_eq!(
        plan.status,
        pb::GraspStatus::ForceClosure as i32,
        "{}",
        plan.message
    );
    let n = plan.fingers.len();
    let g = dense(&plan.grasp_matrix);
    let f = dense(&plan.friction_matrix);
    assert_eq!(g.ncols(), 3 * n);
    assert_eq!(f.ncols(), 3 * n);
    let lambda = DVector::from_iterator(
        3 * n,
        plan.fingers.iter().flat_map(|fp| {
            let l = vector(&fp.lambda);
            [l.x, l.y, l.z]
        }),
    );
    let eta = plan.eta;
    assert!(eta > 0.0, "eta {eta}");
    let wrench = &g * &lambda;
    assert!(wrench.amax() < TOL, "G lambda = {wrench}");
    let slack = &f * &lambda;
    assert!(
        slack.iter().all(|s| *s >= eta - TOL),
        "F lambda = {slack}, eta = {eta}"
    );
    let normal_sum: f64 = plan.fingers.iter().map(|fp| vector(&fp.lambda).x).sum();
    assert!(normal_sum <= n as f64 + TOL, "e lambda = {normal_sum}");
    eta
}

/// SIGTERM, then the exit status (must come within 5 s).
pub async fn terminate(svc: &mut Service) -> ExitStatus {
    svc.process
        .terminate(Duration::from_secs(5))
        .await
        .expect("exit within 5 s after SIGTERM")
}
