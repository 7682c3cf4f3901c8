//! Fingertip kinematics of the embedded Allegro model: closed-form spot checks, Jacobian
//! against central finite differences, limits and names read from the MJCF.

use handsync_hand::{Finger, HandModel, NUM_JOINTS};
use nalgebra::{SVector, Vector3};
use proptest::prelude::*;

#[test]
fn middle_finger_straight_is_the_sum_of_its_links() {
    // mf_base at z=0.0007 with identity rotation; links 0.0164 + 0.054 + 0.0384 along z, then
    // the fingertip site 0.029 out on the tip capsule's axis.
    let hand = HandModel::allegro_left();
    let p = hand.fingertip_position(Finger::Middle, &SVector::zeros());
    let expected = Vector3::new(0.0, 0.0, 0.0007 + 0.0164 + 0.054 + 0.0384 + 0.029);
    assert!((p - expected).norm() < 1e-12, "{p:?}");
}

#[test]
fn middle_finger_flexes_towards_palmar_x() {
    // Joint 1 (axis +y) by π/2 turns the whole finger beyond the proximal joint onto +x.
    let hand = HandModel::allegro_left();
    let q = SVector::<f64, 4>::new(0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0);
    let p = hand.fingertip_position(Finger::Middle, &q);
    let expected = Vector3::new(0.054 + 0.0384 + 0.029, 0.0, 0.0007 + 0.0164);
    assert!((p - expected).norm() < 1e-12, "{p:?}");
}

#[test]
fn limits_torques_and_names_come_from_the_mjcf() {
    let hand = HandModel::allegro_left();
    assert_eq!(hand.joint_limits(Finger::Index)[1], (-0.196, 1.61));
    assert_eq!(hand.joint_limits(Finger::Thumb)[0], (0.263, 1.396));
    assert_eq!(hand.joint_limits(Finger::Thumb)[3], (-0.162, 1.719));
    for f in Finger::ALL {
        assert_eq!(hand.torque_limit(f), [0.7; 4]);
    }
    assert_eq!(
        hand.joint_names(Finger::Ring),
        ["rfj0", "rfj1", "rfj2", "rfj3"]
    );
    assert_eq!(
        hand.joint_names(Finger::Thumb),
        ["thj0", "thj1", "thj2", "thj3"]
    );
    let thumb_tip = hand.fingertip_capsule(Finger::Thumb);
    assert_eq!((thumb_tip.radius, thumb_tip.half_length), (0.012, 0.008));
    // The capsule at 0.035 on the distal body's z axis, the site at 0.043 (its distal centre).
    assert!((thumb_tip.center - Vector3::new(0.0, 0.0, -0.008)).norm() < 1e-15);
    let index_tip = hand.fingertip_capsule(Finger::Index);
    assert!((index_tip.center - Vector3::new(0.0, 0.0, -0.010)).norm() < 1e-15);
}

#[test]
fn finger_joints_slices_the_hand_vector_in_model_order() {
    let q = SVector::<f64, NUM_JOINTS>::from_fn(|i, _| i as f64);
    assert_eq!(
        HandModel::finger_joints(&q, Finger::Thumb),
        SVector::<f64, 4>::new(12.0, 13.0, 14.0, 15.0)
    );
}

fn finger_and_q() -> impl Strategy<Value = (Finger, [f64; 4])> {
    (0usize..4, prop::array::uniform4(0.0f64..1.0)).prop_map(|(i, u)| {
        let finger = Finger::ALL[i];
        let hand = HandModel::allegro_left();
        let lim = hand.joint_limits(finger);
        (
            finger,
            [0, 1, 2, 3].map(|j| lim[j].0 + u[j] * (lim[j].1 - lim[j].0)),
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn jacobian_matches_central_differences((finger, q) in finger_and_q()) {
        let hand = HandModel::allegro_left();
        let q = SVector::<f64, 4>::from(q);
        let jac = hand.fingertip_jacobian(finger, &q);
        let h = 1e-6;
        for j in 0..4 {
            let mut qp = q;
            let mut qm = q;
            qp[j] += h;
            qm[j] -= h;
            let fd = (hand.fingertip_position(finger, &qp) - hand.fingertip_position(finger, &qm)) / (2.0 * h);
            prop_assert!((fd - jac.column(j)).norm() < 1e-8, "joint {j}: fd {fd:?} vs {:?}", jac.column(j));
        }
        let (pose, jac2) = hand.fingertip_pose_and_jacobian(finger, &q);
        prop_assert_eq!(pose, hand.fingertip_pose(finger, &q));
        prop_assert_eq!(jac, jac2);
    }
}
