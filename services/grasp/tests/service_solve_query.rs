//! The real `handsync-grasp` binary answers `grasp/solve` statelessly: a symmetric
//! three-finger problem and a four-finger spatial one come back force closure, and every LP
//! constraint holds on the returned λ with the returned G and F; η matches the library.
//! The service then exits 0 on SIGTERM.

mod service_support;

use handsync_grasp::{ContactFrame, Friction, GraspProblem, solve_force_closure};
use handsync_proto::v1 as pb;
use nalgebra::Vector3;
use service_support::*;

fn ring(n: usize, r: f64) -> Vec<ContactFrame> {
    (0..n)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            let p = Vector3::new(a.cos(), a.sin(), 0.0) * r;
            ContactFrame::from_normal_in_plane(p, -p, Vector3::z()).unwrap()
        })
        .collect()
}

fn tetrahedron(r: f64) -> Vec<ContactFrame> {
    [
        Vector3::new(1.0, 1.0, 1.0),
        Vector3::new(1.0, -1.0, -1.0),
        Vector3::new(-1.0, 1.0, -1.0),
        Vector3::new(-1.0, -1.0, 1.0),
    ]
    .iter()
    .map(|v| {
        let p = v.normalize() * r;
        ContactFrame::from_normal(p, -p).unwrap()
    })
    .collect()
}

const FINGERS: [pb::Finger; 4] = [
    pb::Finger::Thumb,
    pb::Finger::Index,
    pb::Finger::Middle,
    pb::Finger::Ring,
];

fn problem(contacts: &[ContactFrame], mu: f64, model: pb::GraspModel) -> pb::GraspProblem {
    pb::GraspProblem {
        contacts: contacts
            .iter()
            .zip(FINGERS)
            .map(|(c, f)| contact_message(c, f))
            .collect(),
        object_com: Some(pb::Vec3::default()),
        nominal_friction: mu,
        normal_error_rad: 0.0,
        model: model as i32,
        stiffness: 150.0,
        ..Default::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn solve_queries_satisfy_every_constraint_and_match_the_library() {
    let mut svc = start(&[]).await;
    let mu = 0.6;

    // symmetric three-finger planar grasp
    let contacts = ring(3, 0.04);
    let plan = query(
        &svc.session,
        query_problem(&problem(&contacts, mu, pb::GraspModel::Planar)),
    )
    .await;
    let eta = check_constraints(&plan);
    let lib = GraspProblem::planar(
        contacts.clone(),
        Vector3::zeros(),
        Friction::exact(mu).unwrap(),
    )
    .build()
    .unwrap();
    let lib_eta = solve_force_closure(&lib).unwrap().outcome.eta().unwrap();
    assert!(
        (eta - lib_eta).abs() < TOL,
        "service {eta} vs library {lib_eta}"
    );
    assert!(
        (eta - mu / 2f64.sqrt()).abs() < TOL,
        "symmetric optimum mu cos(pi/4)"
    );
    assert_eq!(dense(&plan.grasp_matrix).shape(), (3, 9));
    assert_eq!(dense(&plan.friction_matrix).shape(), (12, 9));
    assert!(plan.solve_time_us > 0.0);
    assert!(!plan.stale);
    for (fp, (c, f)) in plan.fingers.iter().zip(contacts.iter().zip(FINGERS)) {
        assert_eq!(fp.finger, f as i32);
        assert!((vector(&fp.x1) - c.position()).norm() < 1e-12);
        // Eq. 16 with K_x = 150 N/m isotropic: x2 = x1 + R λ / 150
        let expect = c.position() + c.rotation() * vector(&fp.lambda) / 150.0;
        assert!((vector(&fp.x2) - expect).norm() < 1e-12);
        assert!(fp.coupled);
    }

    // Eq. 17: a planar desired object velocity [ẋ, ẏ, θ̇_z] (virtual axes) shifts x2
    let mut moving = problem(&contacts, mu, pb::GraspModel::Planar);
    moving.desired_object_velocity = Some(pb::Vec3 {
        x: 0.0,
        y: 0.0,
        z: 0.5,
    });
    moving.time_step = 0.01;
    let turned = query(&svc.session, query_problem(&moving)).await;
    check_constraints(&turned);
    for (a, b) in plan.fingers.iter().zip(&turned.fingers) {
        let shift = vector(&b.x2) - vector(&a.x2);
        // z_v = +z (the ring runs counter-clockwise about +z): displacement (ω δ ẑ) × (x1 − c)
        let expect = Vector3::new(0.0, 0.0, 0.5 * 0.01).cross(&vector(&a.x1));
        assert!((shift - expect).norm() < 1e-9, "shift {shift} vs {expect}");
    }

    // four fingers, spatial
    let contacts = tetrahedron(0.035);
    let plan = query(
        &svc.session,
        query_problem(&problem(&contacts, 0.5, pb::GraspModel::Unspecified)),
    )
    .await;
    let eta = check_constraints(&plan);
    assert_eq!(dense(&plan.grasp_matrix).shape(), (6, 12));
    let lib = GraspProblem::spatial(contacts, Vector3::zeros(), Friction::exact(0.5).unwrap())
        .build()
        .unwrap();
    let lib_eta = solve_force_closure(&lib).unwrap().outcome.eta().unwrap();
    assert!(
        (eta - lib_eta).abs() < TOL,
        "service {eta} vs library {lib_eta}"
    );

    // the README's worked example (thumb-index-middle, mu_n 0.8, eps_nm 5.70°), full frames
    let z = Vector3::z();
    let contacts = vec![
        ContactFrame::from_normal_in_plane(
            Vector3::new(0.035, 0.0, 0.0),
            Vector3::new(-1.0, 0.1, 0.0),
            z,
        )
        .unwrap(),
        ContactFrame::from_normal_in_plane(
            Vector3::new(-0.02, 0.025, 0.0),
            Vector3::new(0.6, -1.0, 0.0),
            z,
        )
        .unwrap(),
        ContactFrame::from_normal_in_plane(
            Vector3::new(-0.025, -0.018, 0.0),
            Vector3::new(0.7, 0.8, 0.0),
            z,
        )
        .unwrap(),
    ];
    let com = Vector3::new(0.002, 0.001, 0.0);
    let eps = handsync_grasp::TABLE_IV_NORMAL_ERROR_DEG.to_radians();
    let mut p = problem(&contacts, 0.8, pb::GraspModel::Planar);
    p.object_com = Some(vec3(&com));
    p.normal_error_rad = eps;
    let plan = query(&svc.session, query_problem(&p)).await;
    let eta = check_constraints(&plan);
    let lib = GraspProblem::planar(contacts, com, Friction::new(0.8, eps).unwrap())
        .plane_normal(z)
        .build()
        .unwrap();
    let lib_eta = solve_force_closure(&lib).unwrap().outcome.eta().unwrap();
    assert!(
        (eta - lib_eta).abs() < TOL,
        "service {eta} vs library {lib_eta}"
    );
    assert!(
        (eta - 0.465336).abs() < 1e-6,
        "README's worked example: eta {eta}"
    );

    let status = terminate(&mut svc).await;
    assert!(status.success(), "exit status {status}");
}
