//! One worked example: a planar thumb-index-middle grasp (synthetic geometry, metres, hand
//! frame), μ_n = 0.8 and the paper's Table IV normal error ε_nm = 5.70°.
//! Contacts in; G, F, λ and η out; then the Eq. 16 / Eq. 17 attractors.
//!
//! Run: `cargo run -p handsync-grasp --example worked_example`

use handsync_grasp::{
    ContactFrame, Friction, GraspOutcome, GraspProblem, ObjectTwist, Stiffness,
    TABLE_IV_NORMAL_ERROR_DEG, grasp_attractor, manipulation_attractor, solve_force_closure,
};
use nalgebra::Vector3;

fn main() -> anyhow::Result<()> {
    let z = Vector3::z();
    let contacts = vec![
        // thumb opposing index and middle
        ContactFrame::from_normal_in_plane(
            Vector3::new(0.035, 0.0, 0.0),
            Vector3::new(-1.0, 0.1, 0.0),
            z,
        )?,
        ContactFrame::from_normal_in_plane(
            Vector3::new(-0.02, 0.025, 0.0),
            Vector3::new(0.6, -1.0, 0.0),
            z,
        )?,
        ContactFrame::from_normal_in_plane(
            Vector3::new(-0.025, -0.018, 0.0),
            Vector3::new(0.7, 0.8, 0.0),
            z,
        )?,
    ];
    let com = Vector3::new(0.002, 0.001, 0.0);
    let friction = Friction::new(0.8, TABLE_IV_NORMAL_ERROR_DEG.to_radians())?;
    let problem = GraspProblem::planar(contacts, com, friction)
        .plane_normal(z)
        .build()?;

    println!("contacts in (hand frame, m):");
    for (i, c) in problem.contacts().iter().enumerate() {
        let (p, n, t, o) = (c.position(), c.normal(), c.tangent(), c.other_tangent());
        println!(
            "  {i}: p = [{:+.4} {:+.4} {:+.4}]  n = [{:+.4} {:+.4} {:+.4}]  t = [{:+.4} {:+.4} {:+.4}]  o = [{:+.0} {:+.0} {:+.0}]",
            p.x, p.y, p.z, n.x, n.y, n.z, t.x, t.y, t.z, o.x, o.y, o.z
        );
    }
    println!("object COM = {:?}", com.as_slice());
    println!(
        "mu = mu_n - tan(eps_nm) = {} - tan({}°) = {:.4}; pyramid: {} facets",
        friction.nominal(),
        TABLE_IV_NORMAL_ERROR_DEG,
        friction.mu(),
        problem.pyramid().facets()
    );
    let vf = problem.virtual_frame();
    println!(
        "virtual frame: origin {:.4?}, R_v = {:.4}",
        vf.origin().as_slice(),
        vf.rotation()
    );

    let sol = solve_force_closure(&problem)?;
    println!(
        "G (rows f_x, f_y, m_z in virtual axes; columns lambda_1..3 = [f_n f_t f_o] each) = {:.4}",
        sol.grasp_matrix
    );
    println!("F = {:.4}", sol.friction_matrix);
    println!(
        "clarabel: {:?} in {} iterations; setup {:.1} µs, solve {:.1} µs",
        sol.status,
        sol.iterations,
        sol.timing.setup.as_secs_f64() * 1e6,
        sol.timing.solve.as_secs_f64() * 1e6
    );
    let GraspOutcome::ForceClosure { eta, lambda } = &sol.outcome else {
        anyhow::bail!("expected force closure, got {:?}", sol.outcome);
    };
    println!(
        "eta = {eta:.6}   (upper bound mu cos(pi/m) = {:.6})",
        problem.pyramid().margin_bound(friction.mu())
    );
    let kx = Stiffness::isotropic(200.0)?;
    let twist = ObjectTwist::Planar(Vector3::new(0.0, 0.0, 0.5)); // rotate at 0.5 rad/s about z_v
    let delta = 0.01;
    for (i, l) in lambda.iter().enumerate() {
        let c = &problem.contacts()[i];
        let f = c.rotation() * l;
        let x2 = grasp_attractor(c, l, &kx)?;
        let x2m = manipulation_attractor(&problem, i, l, &kx, &twist, delta)?;
        println!(
            "  lambda_{i} = [{:.4} {:+.4} {:+.4}]  f_hand = [{:+.4} {:+.4} {:+.4}]  Eq. 16 x2 = [{:+.5} {:+.5} {:+.5}]  Eq. 17 x2 = [{:+.5} {:+.5} {:+.5}]",
            l.x, l.y, l.z, f.x, f.y, f.z, x2.x, x2.y, x2.z, x2m.x, x2m.y, x2m.z
        );
    }
    let x = nalgebra::DVector::from_iterator(9, lambda.iter().flat_map(|l| l.iter().copied()));
    println!(
        "check: |G lambda|_inf = {:.2e}, min(F lambda) - eta = {:.2e}, e lambda = {:.6}",
        (&sol.grasp_matrix * &x).amax(),
        (&sol.friction_matrix * &x).min() - eta,
        lambda.iter().map(|l| l.x).sum::<f64>()
    );
    println!(
        "(K_x = 200 N/m isotropic; Eq. 17 with zeta_dot = [0, 0, 0.5 rad/s], delta = {delta} s)"
    );
    Ok(())
}
