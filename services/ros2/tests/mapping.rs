//! The joint mapping: the documented table, by name in any order, refusals.

use handsync_proto::v1 as pb;
use handsync_ros2::msgs::{Float64MultiArray, JointState, Time};
use handsync_ros2::{FingerOrder, JointMap, MapError, TorqueLimits, topic_key};

/// handsync joint `i` carries `i + offset` so that a misplaced value is visible.
fn values(offset: f64) -> Vec<f64> {
    (0..16).map(|i| i as f64 + offset).collect()
}

#[test]
fn thumb_first_table() {
    let m = JointMap::new("", FingerOrder::ThumbFirst).unwrap();
    // handsync: index 0–3, middle 4–7, ring 8–11, thumb 12–15.
    assert_eq!(m.ros_name(0), Some("joint10"));
    assert_eq!(m.ros_name(3), Some("joint13"));
    assert_eq!(m.ros_name(4), Some("joint20"));
    assert_eq!(m.ros_name(8), Some("joint30"));
    assert_eq!(m.ros_name(11), Some("joint33"));
    assert_eq!(m.ros_name(12), Some("joint00"));
    assert_eq!(m.ros_name(15), Some("joint03"));
    assert_eq!(m.ros_name(16), None);
    let want: Vec<String> = (0..4)
        .flat_map(|f| (0..4).map(move |j| format!("joint{f}{j}")))
        .collect();
    assert_eq!(m.command_joints(), want);
}

#[test]
fn index_first_table_with_prefix() {
    let m = JointMap::new("ah_", FingerOrder::IndexFirst).unwrap();
    assert_eq!(m.ros_name(0), Some("ah_joint00"));
    assert_eq!(m.ros_name(12), Some("ah_joint30"));
    assert_eq!(m.index_of("ah_joint21"), Some(9));
    assert_eq!(m.index_of("joint21"), None);
    assert!(JointMap::new("bad prefix", FingerOrder::ThumbFirst).is_err());
}

/// A ROS JointState with the joints in `names` order, each value `base + handsync index`.
fn ros_state(m: &JointMap, order: &[usize]) -> JointState {
    let name: Vec<String> = order
        .iter()
        .map(|&i| m.ros_name(i).unwrap().to_string())
        .collect();
    let pick = |off: f64| order.iter().map(|&i| i as f64 + off).collect();
    JointState {
        header: Default::default(),
        name,
        position: pick(0.0),
        velocity: pick(100.0),
        effort: pick(200.0),
    }
}

#[test]
fn joint_state_is_mapped_by_name_in_any_order() {
    let m = JointMap::new("left_", FingerOrder::ThumbFirst).unwrap();
    // Sorted by ROS name (thumb first, as joint_state_broadcaster usually lists them), and
    // reversed, and shuffled.
    let sorted: Vec<usize> = (12..16).chain(0..12).collect();
    let reversed: Vec<usize> = (0..16).rev().collect();
    let shuffled = vec![5, 12, 0, 9, 15, 3, 7, 1, 14, 10, 2, 13, 8, 6, 11, 4];
    for order in [sorted, reversed, shuffled] {
        let mut js = ros_state(&m, &order);
        js.header.stamp = Time { sec: 3, nanosec: 4 };
        let out = m.joint_state_from_ros(&js).unwrap();
        assert_eq!(out.position, values(0.0), "order {order:?}");
        assert_eq!(out.velocity, values(100.0));
        assert_eq!(out.measured_torque, values(200.0));
        assert_eq!(out.header.unwrap().stamp_ns, 3_000_000_004);
    }
}

#[test]
fn effort_is_optional_position_and_velocity_are_not() {
    let m = JointMap::new("", FingerOrder::ThumbFirst).unwrap();
    let all: Vec<usize> = (0..16).collect();
    let mut js = ros_state(&m, &all);
    js.effort.clear();
    assert!(
        m.joint_state_from_ros(&js)
            .unwrap()
            .measured_torque
            .is_empty()
    );
    js.velocity.clear();
    assert_eq!(
        m.joint_state_from_ros(&js),
        Err(MapError::WrongSize {
            what: "velocity",
            got: 0,
            expected: 16
        })
    );
}

#[test]
fn bad_joint_states_are_refused() {
    let m = JointMap::new("", FingerOrder::ThumbFirst).unwrap();
    let all: Vec<usize> = (0..16).collect();
    let good = ros_state(&m, &all);

    let mut js = good.clone();
    js.position[7] = f64::NAN;
    assert!(matches!(
        m.joint_state_from_ros(&js),
        Err(MapError::NonFinite {
            what: "position",
            index: 7,
            ..
        })
    ));
    let mut js = good.clone();
    js.effort[0] = f64::INFINITY;
    assert!(matches!(
        m.joint_state_from_ros(&js),
        Err(MapError::NonFinite { what: "effort", .. })
    ));
    let mut js = good.clone();
    js.name[3] = "wrist".into();
    assert!(matches!(
        m.joint_state_from_ros(&js),
        Err(MapError::UnknownJoint { .. })
    ));
    let mut js = good.clone();
    js.name[3] = js.name[4].clone();
    assert!(matches!(
        m.joint_state_from_ros(&js),
        Err(MapError::DuplicateJoint(_))
    ));
    let mut js = good.clone();
    js.name.pop();
    assert!(matches!(
        m.joint_state_from_ros(&js),
        Err(MapError::WrongSize { what: "name", .. })
    ));
    let mut js = good;
    js.position.pop();
    assert!(matches!(
        m.joint_state_from_ros(&js),
        Err(MapError::WrongSize {
            what: "position",
            ..
        })
    ));
}

#[test]
fn command_goes_out_in_the_controller_order() {
    let m = JointMap::new("", FingerOrder::ThumbFirst).unwrap();
    let cmd = pb::TorqueCommand {
        torque: values(0.0),
        ..Default::default()
    };
    let out = m.command_to_ros(&cmd).unwrap();
    // joint00..03 are the thumb (handsync 12..15), then index 0..3, middle, ring.
    let want: Vec<f64> = (12..16).chain(0..12).map(|i| i as f64).collect();
    assert_eq!(out.data, want);
    assert!(out.dim.is_empty());
    assert_eq!(m.command_from_ros(&out).unwrap(), values(0.0));

    // A controller whose `joints` list another order.
    let joints: Vec<String> = (0..16)
        .rev()
        .map(|i| m.ros_name(i).unwrap().to_string())
        .collect();
    let m2 = m.clone().with_command_joints(&joints).unwrap();
    let out = m2.command_to_ros(&cmd).unwrap();
    assert_eq!(
        out.data,
        (0..16).rev().map(|i| i as f64).collect::<Vec<_>>()
    );
    assert!(m.clone().with_command_joints(&joints[..15]).is_err());

    let mut bad = cmd.clone();
    bad.torque[2] = f64::NAN;
    assert!(m.command_to_ros(&bad).is_err());
    bad.torque = vec![0.0; 15];
    assert!(m.command_to_ros(&bad).is_err());
    assert!(
        m.command_from_ros(&Float64MultiArray {
            data: vec![0.0; 3],
            ..Default::default()
        })
        .is_err()
    );
}

#[test]
fn topic_keys_follow_the_bridge() {
    assert_eq!(topic_key("/", "/joint_states").unwrap(), "joint_states");
    assert_eq!(topic_key("", "/joint_states").unwrap(), "joint_states");
    assert_eq!(
        topic_key("/bot1", "/allegro_hand_effort_controller/commands").unwrap(),
        "bot1/allegro_hand_effort_controller/commands"
    );
    assert!(topic_key("/", "/joint states").is_err());
    assert!(topic_key("/", "/a/*").is_err());
    assert_eq!(
        handsync_ros2::commands_topic("my_ctrl").unwrap(),
        "/my_ctrl/commands"
    );
}

#[test]
fn frames_refuse_nan_missing_and_unknown_fingers() {
    use handsync_ros2::frames;
    let good = pb::ContactFrame {
        finger: pb::Finger::Thumb as i32,
        point: Some([0.0, 0.0, 0.1].into()),
        normal: Some([1.0, 0.0, 0.0].into()),
        force: 3.0,
        ..Default::default()
    };
    let (f, w) = frames::contact_wrench(&good).unwrap();
    assert_eq!(f, pb::Finger::Thumb);
    assert_eq!((w.force.x, w.header.frame_id.as_str()), (3.0, "palm"));
    assert_eq!(
        frames::contact_transform(&good).unwrap().child_frame_id,
        "contact_thumb"
    );
    let mut c = good.clone();
    c.normal = Some([f64::NAN, 0.0, 0.0].into());
    assert!(matches!(
        frames::contact_wrench(&c),
        Err(MapError::NonFinite { .. })
    ));
    let mut c = good.clone();
    c.finger = 0;
    assert_eq!(frames::contact_wrench(&c), Err(MapError::UnknownFinger(0)));
    let mut c = good;
    c.point = None;
    assert_eq!(
        frames::contact_transform(&c),
        Err(MapError::Missing("point"))
    );
    let o = pb::ObjectState {
        position: Some([0.0, 0.0, 0.0].into()),
        orientation: Some(pb::Quat {
            w: 0.0,
            x: 0.0,
            y: 0.0,
            z: 0.0,
        }),
        ..Default::default()
    };
    assert!(frames::object_transform(&o).is_err());
}

#[test]
fn torque_limits_clamp_before_the_reordering_and_never_widen() {
    let m = JointMap::new("", FingerOrder::ThumbFirst).unwrap();
    // Joint i's range [-(0.1 + i/100), 0.2 + i/100]: a value misplaced by the reordering would
    // be clamped into another joint's range.
    let ranges = std::array::from_fn(|i| (-(0.1 + i as f64 / 100.0), 0.2 + i as f64 / 100.0));
    let limits = TorqueLimits::new(ranges).unwrap();
    let mut torque = vec![0.0; 16];
    torque[0] = 5.0; // index base: clamped to 0.2
    torque[12] = -5.0; // thumb base: clamped to -0.22
    torque[13] = f64::INFINITY; // refused, not clamped
    let cmd = pb::TorqueCommand {
        torque: torque.clone(),
        ..Default::default()
    };
    assert!(matches!(
        m.command_to_ros_limited(&cmd, &limits),
        Err(MapError::NonFinite { index: 13, .. })
    ));
    torque[13] = 0.1; // inside thumb 1's range [-0.23, 0.33]
    torque[15] = 0.35; // thumb 3: [-0.25, 0.35]: on the bound, kept
    let cmd = pb::TorqueCommand {
        torque,
        ..Default::default()
    };
    let (out, clamped) = m.command_to_ros_limited(&cmd, &limits).unwrap();
    assert_eq!(clamped, 2);
    let back = m.command_from_ros(&out).unwrap();
    let mut want = vec![0.0; 16];
    want[0] = 0.2;
    want[12] = -0.22;
    want[13] = 0.1;
    want[15] = 0.35;
    assert_eq!(back, want);
    // joint00 (the controller's first) is the thumb base.
    assert_eq!(out.data[0], -0.22);

    // Tightened, never widened.
    let capped = limits.capped(0.15).unwrap();
    assert_eq!(capped.range(0), (-0.1, 0.15));
    assert_eq!(capped.range(15), (-0.15, 0.15));
    assert_eq!(limits.capped(10.0).unwrap(), limits);
    assert!(limits.capped(f64::NAN).is_err());
    assert!(limits.capped(-1.0).is_err());

    // A NaN given to clamp directly becomes zero torque; ranges must hold 0 and be finite.
    let mut v = [f64::NAN, 1.0, -1.0];
    assert_eq!(TorqueLimits::symmetric(0.7).unwrap().clamp(&mut v), 3);
    assert_eq!(v, [0.0, 0.7, -0.7]);
    assert!(TorqueLimits::symmetric(-0.1).is_err());
    assert!(TorqueLimits::symmetric(f64::INFINITY).is_err());
    let mut bad = ranges;
    bad[3] = (0.1, 0.5);
    assert!(TorqueLimits::new(bad).is_err());
}
