//! Degenerate input is rejected with a clear error before any LP is built.

mod common;

use common::*;
use handsync_grasp::{
    ContactFrame, Friction, FrictionPyramid, GraspError, GraspProblem, MAX_CONTACTS,
};
use nalgebra::Vector3;

fn mu() -> Friction {
    Friction::exact(0.5).unwrap()
}

#[test]
fn fewer_than_two_contacts() {
    let one = ring_contacts(1, 0.03, Vector3::zeros());
    let e = GraspProblem::planar(one, Vector3::zeros(), mu())
        .plane_normal(Vector3::z())
        .build()
        .unwrap_err();
    assert_eq!(e, GraspError::TooFewContacts { got: 1 });
    let e = GraspProblem::spatial(vec![], Vector3::zeros(), mu())
        .build()
        .unwrap_err();
    assert_eq!(e, GraspError::TooFewContacts { got: 0 });
}

#[test]
fn too_many_contacts() {
    let many = ring_contacts(MAX_CONTACTS + 1, 0.03, Vector3::zeros());
    let e = GraspProblem::spatial(many, Vector3::zeros(), mu())
        .build()
        .unwrap_err();
    assert!(matches!(e, GraspError::TooManyContacts { .. }));
}

#[test]
fn coincident_contacts() {
    let mut cs = ring_contacts(3, 0.03, Vector3::zeros());
    let dup = ContactFrame::from_normal(
        cs[0].position() + Vector3::new(1e-8, 0.0, 0.0),
        cs[0].normal(),
    )
    .unwrap();
    cs.push(dup);
    let e = GraspProblem::spatial(cs, Vector3::zeros(), mu())
        .build()
        .unwrap_err();
    assert!(
        matches!(e, GraspError::CoincidentContacts { a: 0, b: 3, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("coincide"));
}

#[test]
fn zero_and_non_finite_normals_and_positions() {
    let p = Vector3::new(0.03, 0.0, 0.0);
    assert!(matches!(
        ContactFrame::from_normal(p, Vector3::zeros()),
        Err(GraspError::ZeroVector { .. })
    ));
    assert!(matches!(
        ContactFrame::from_normal(p, Vector3::new(1e-12, 0.0, 0.0)),
        Err(GraspError::ZeroVector { .. })
    ));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(
            ContactFrame::from_normal(p, Vector3::new(bad, 0.0, 1.0)),
            Err(GraspError::NonFinite { .. })
        ));
        assert!(matches!(
            ContactFrame::from_normal(Vector3::new(0.0, bad, 0.0), Vector3::x()),
            Err(GraspError::NonFinite { .. })
        ));
        let cs = ring_contacts(3, 0.03, Vector3::zeros());
        let e = GraspProblem::spatial(cs, Vector3::new(0.0, 0.0, bad), mu())
            .build()
            .unwrap_err();
        assert!(matches!(e, GraspError::NonFinite { .. }));
        let cs = ring_contacts(2, 0.03, Vector3::zeros());
        let e = GraspProblem::planar(cs, Vector3::zeros(), mu())
            .plane_normal(Vector3::new(bad, 0.0, 1.0))
            .build();
        assert!(matches!(e, Err(GraspError::NonFinite { .. })));
        assert!(matches!(
            Friction::new(bad, 0.0),
            Err(GraspError::NonFinite { .. })
        ));
        assert!(matches!(
            Friction::new(0.5, bad),
            Err(GraspError::NonFinite { .. })
        ));
    }
}

#[test]
fn frames_that_are_not_orthonormal() {
    let p = Vector3::zeros();
    assert!(matches!(
        ContactFrame::new(p, Vector3::x(), Vector3::new(0.0, 1.0, 0.01), Vector3::z()),
        Err(GraspError::NotUnit { .. }) | Err(GraspError::NotOrthogonal { .. })
    ));
    assert_eq!(
        ContactFrame::new(p, Vector3::x(), Vector3::z(), Vector3::y()),
        Err(GraspError::LeftHanded)
    );
}

#[test]
fn normal_pointing_out_of_the_object() {
    let mut cs = ring_contacts(3, 0.03, Vector3::zeros());
    cs[1] = ContactFrame::from_normal(cs[1].position(), -cs[1].normal()).unwrap();
    let e = GraspProblem::spatial(cs.clone(), Vector3::zeros(), mu())
        .build()
        .unwrap_err();
    assert!(
        matches!(e, GraspError::NormalAwayFromObject { contact: 1, .. }),
        "{e}"
    );
    // non-convex objects may opt out of the check
    assert!(
        GraspProblem::spatial(cs, Vector3::zeros(), mu())
            .allow_normals_away_from_com()
            .build()
            .is_ok()
    );
}

#[test]
fn planar_problem_with_undetermined_plane() {
    let pair = tilted_pair(0.03, 0.0);
    let e = GraspProblem::planar(pair.clone(), Vector3::zeros(), mu())
        .build()
        .unwrap_err();
    assert_eq!(e, GraspError::PlaneUndetermined);
    let e = GraspProblem::planar(pair.clone(), Vector3::zeros(), mu())
        .plane_normal(Vector3::zeros())
        .build();
    assert!(matches!(e, Err(GraspError::ZeroVector { .. })));
    assert!(
        GraspProblem::planar(pair, Vector3::zeros(), mu())
            .plane_normal(Vector3::z())
            .build()
            .is_ok()
    );
}

#[test]
fn bad_parameters() {
    assert!(matches!(
        FrictionPyramid::new(2),
        Err(GraspError::InvalidFacetCount { .. })
    ));
    let cs = ring_contacts(3, 0.03, Vector3::zeros());
    for d in [0.0, -1.0, f64::NAN] {
        let e = GraspProblem::spatial(cs.clone(), Vector3::zeros(), mu())
            .min_contact_separation(d)
            .build();
        assert!(matches!(e, Err(GraspError::NotPositive { .. })));
    }
    let o = handsync_grasp::SolverOptions {
        eta_tolerance: f64::NAN,
        ..Default::default()
    };
    assert!(handsync_grasp::ForceClosureSolver::new(o).is_err());
}
