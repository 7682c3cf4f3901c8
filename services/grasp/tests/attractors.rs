//! Attractors from a solved grasp (Eq. 16, Eq. 17).

mod common;

use common::*;
use handsync_grasp::{
    ObjectTwist, Stiffness, grasp_attractor, manipulation_attractor, solve_force_closure,
};
use nalgebra::{Matrix3, Vector3};

#[test]
fn eq16_attractor_offsets_balance_for_isotropic_stiffness() {
    // Σ K_x (x2 − x1) = Σ R_i λ_i = the net contact force, which Gλ = 0 makes zero.
    let cs = vec![
        handsync_grasp::ContactFrame::from_normal(
            Vector3::new(0.035, 0.0, 0.0),
            Vector3::new(-1.0, 0.3, 0.1),
        )
        .unwrap(),
        handsync_grasp::ContactFrame::from_normal(
            Vector3::new(-0.02, 0.025, 0.004),
            Vector3::new(0.5, -1.0, 0.0),
        )
        .unwrap(),
        handsync_grasp::ContactFrame::from_normal(
            Vector3::new(-0.025, -0.018, -0.003),
            Vector3::new(0.8, 0.9, 0.1),
        )
        .unwrap(),
    ];
    let p = spatial(cs, Vector3::zeros(), 0.8, 4);
    let sol = solve_force_closure(&p).unwrap();
    assert_constraints(&p, &sol);
    let lambda = sol.outcome.lambda().unwrap();
    let k = 150.0;
    let kx = Stiffness::isotropic(k).unwrap();
    let mut net = Vector3::zeros();
    for (c, l) in p.contacts().iter().zip(lambda) {
        let x2 = grasp_attractor(c, l, &kx).unwrap();
        let offset = x2 - c.position();
        // the attractor lies inside the object: along the pushing direction
        assert!(offset.dot(&c.normal()) > 0.0);
        net += offset * k;
    }
    assert!(net.norm() < 1e-6, "net force {net}");
}

#[test]
fn eq16_with_anisotropic_stiffness() {
    let kmat = Matrix3::new(200.0, 10.0, 0.0, 10.0, 100.0, 0.0, 0.0, 0.0, 50.0);
    let kx = Stiffness::new(kmat).unwrap();
    let c = &ring_contacts(3, 0.04, Vector3::zeros())[0];
    let l = Vector3::new(1.0, 0.2, -0.1);
    let x2 = grasp_attractor(c, &l, &kx).unwrap();
    assert!((kmat * (x2 - c.position()) - c.rotation() * l).norm() < 1e-12);
}

#[test]
fn eq17_planar_rotation_moves_contacts_tangentially() {
    let p = planar(
        ring_contacts(3, 0.04, Vector3::zeros()),
        Vector3::zeros(),
        0.5,
        4,
    );
    let sol = solve_force_closure(&p).unwrap();
    let lambda = sol.outcome.lambda().unwrap();
    let kx = Stiffness::isotropic(100.0).unwrap();
    let (omega, delta) = (0.5, 0.01);
    let twist = ObjectTwist::Planar(Vector3::new(0.0, 0.0, omega));
    for (i, l) in lambda.iter().enumerate() {
        let grasp = grasp_attractor(&p.contacts()[i], l, &kx).unwrap();
        let manip = manipulation_attractor(&p, i, l, &kx, &twist, delta).unwrap();
        let d = manip - grasp;
        let r = p.contacts()[i].position() - p.com();
        // rotation about z_v (the virtual-frame plane normal; ring in x-y, so ±z)
        let z = p.virtual_frame().plane_normal();
        assert!((d - z.cross(&r) * omega * delta).norm() < 1e-12);
        assert!(d.dot(&r).abs() < 1e-12 && (d.norm() - 0.04 * omega * delta).abs() < 1e-12);
    }
}

#[test]
fn eq17_pure_translation_shifts_every_attractor_equally() {
    let p = spatial(
        ring_contacts(3, 0.04, Vector3::zeros()),
        Vector3::zeros(),
        0.5,
        4,
    );
    let sol = solve_force_closure(&p).unwrap();
    let kx = Stiffness::isotropic(100.0).unwrap();
    let v = Vector3::new(0.01, 0.0, -0.02);
    let twist = ObjectTwist::Spatial {
        linear: v,
        angular: Vector3::zeros(),
    };
    for (i, l) in sol.outcome.lambda().unwrap().iter().enumerate() {
        let d = manipulation_attractor(&p, i, l, &kx, &twist, 0.1).unwrap()
            - grasp_attractor(&p.contacts()[i], l, &kx).unwrap();
        assert!((d - p.virtual_frame().rotation() * v * 0.1).norm() < 1e-14);
    }
}
