//! The mapping from handsync messages to Foxglove's, without a bus: frames from telemetry and
//! the object, arrows from contacts, what is refused, the channel table, the throttle.

use foxglove::messages::{Quaternion, scene_entity_deletion};
use handsync_bus::{Keys, message_type_of};
use handsync_foxglove::channels::{self, Source};
use handsync_foxglove::scene::{self, ObjectShape};
use handsync_foxglove::{MapError, Throttle, fingertip_frame, frames, stamp};
use handsync_proto::v1 as pb;
use std::time::{Duration, Instant};

fn header(stamp_ns: u64) -> Option<pb::Header> {
    Some(pb::Header {
        stamp_ns,
        sequence: 7,
        source: "test/0".into(),
        clock: pb::Clock::Sim as i32,
    })
}

fn finger(f: pb::Finger, p: [f64; 3], coupled: bool) -> pb::FingerTelemetry {
    pb::FingerTelemetry {
        finger: f as i32,
        position: Some(p.into()),
        coupled,
        ..Default::default()
    }
}

fn telemetry() -> pb::ControllerTelemetry {
    pb::ControllerTelemetry {
        header: header(2_500_000_001),
        z_coupling: 0.4,
        fingers: vec![
            finger(pb::Finger::Index, [0.01, 0.05, 0.10], true),
            finger(pb::Finger::Middle, [0.00, 0.05, 0.11], true),
            finger(pb::Finger::Ring, [-0.01, 0.05, 0.10], false),
            finger(pb::Finger::Thumb, [0.03, -0.02, 0.06], true),
        ],
        ..Default::default()
    }
}

/// `q` applied to `v` (q v q*).
fn rotate(q: &Quaternion, v: [f64; 3]) -> [f64; 3] {
    let (w, x, y, z) = (q.w, q.x, q.y, q.z);
    let u = [x, y, z];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    // v' = v + 2w (u × v) + 2 u × (u × v)
    let t = cross(u, v);
    let tt = cross(u, t);
    [
        v[0] + 2.0 * (w * t[0] + tt[0]),
        v[1] + 2.0 * (w * t[1] + tt[1]),
        v[2] + 2.0 * (w * t[2] + tt[2]),
    ]
}

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn telemetry_gives_a_palm_to_fingertip_transform_per_finger() {
    let m = telemetry();
    let tf = frames::fingertip_transforms(&m).unwrap();
    assert_eq!(tf.transforms.len(), 4);
    for (t, f) in tf.transforms.iter().zip(&m.fingers) {
        let finger = pb::Finger::try_from(f.finger).unwrap();
        assert_eq!(t.parent_frame_id, "palm");
        assert_eq!(t.child_frame_id, fingertip_frame(finger));
        let tr = t.translation.unwrap();
        let p = f.position.unwrap();
        assert_eq!([tr.x, tr.y, tr.z], [p.x, p.y, p.z]);
        let q = t.rotation.unwrap();
        assert_eq!([q.x, q.y, q.z, q.w], [0.0, 0.0, 0.0, 1.0]);
        let ts = t.timestamp.unwrap();
        assert_eq!((ts.sec(), ts.nsec()), (2, 500_000_001));
    }
    assert_eq!(tf.transforms[3].child_frame_id, "fingertip_thumb");

    let up = scene::fingertips(&m).unwrap();
    let e = &up.entities[0];
    assert_eq!((e.id.as_str(), e.frame_id.as_str()), ("fingertips", "palm"));
    assert_eq!(e.spheres.len(), 4);
    let ring = &e.spheres[2];
    let c = ring.pose.unwrap().position.unwrap();
    assert_eq!([c.x, c.y, c.z], [-0.01, 0.05, 0.10]);
    assert_ne!(
        ring.color, e.spheres[0].color,
        "an uncoupled finger is drawn apart"
    );
}

#[test]
fn a_contact_is_an_arrow_along_its_normal_from_its_point() {
    let m = pb::ContactFrame {
        header: header(1_000),
        finger: pb::Finger::Middle as i32,
        status: pb::ContactStatus::InContact as i32,
        point: Some([0.02, 0.06, 0.11].into()),
        normal: Some([0.0, 0.0, 2.0].into()), // not unit: normalised
        frame: "palm".into(),
        force: 2.0,
        ..Default::default()
    };
    let up = scene::contact(&m, false).unwrap();
    assert!(up.deletions.is_empty());
    let e = &up.entities[0];
    assert_eq!(e.id, "contact/middle");
    assert_eq!(e.frame_id, "palm");
    let a = &e.arrows[0];
    let pose = a.pose.unwrap();
    let p = pose.position.unwrap();
    assert_eq!([p.x, p.y, p.z], [0.02, 0.06, 0.11]);
    let dir = rotate(&pose.orientation.unwrap(), [1.0, 0.0, 0.0]);
    assert!(close(dir, [0.0, 0.0, 1.0], 1e-12), "{dir:?}");
    let want = scene::ARROW_BASE_LENGTH + 2.0 * scene::ARROW_PER_NEWTON;
    assert!((a.shaft_length - want).abs() < 1e-15);

    let gt = scene::contact(&m, true).unwrap();
    assert_eq!(gt.entities[0].id, "contact_gt/middle");
    assert_ne!(gt.entities[0].arrows[0].color, a.color);

    // A huge force is capped.
    let hard = pb::ContactFrame { force: 1e6, ..m };
    let shaft = scene::contact(&hard, false).unwrap().entities[0].arrows[0].shaft_length;
    assert_eq!(shaft, scene::ARROW_MAX_LENGTH);
}

#[test]
fn arrows_point_along_any_normal_even_backwards() {
    for n in [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.3, -0.8, 0.52],
        [-0.999_999, 0.001, 0.0],
    ] {
        let n: [f64; 3] = n;
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let u = [n[0] / l, n[1] / l, n[2] / l];
        let q = scene::rotation_from_x(u);
        let norm = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
        assert!((norm - 1.0).abs() < 1e-12, "{n:?}: |q| = {norm}");
        let d = rotate(&q, [1.0, 0.0, 0.0]);
        assert!(close(d, u, 1e-9), "{n:?} → {d:?}");
    }
}

#[test]
fn a_contact_that_ends_deletes_its_arrow() {
    let m = pb::ContactFrame {
        finger: pb::Finger::Thumb as i32,
        status: pb::ContactStatus::NoContact as i32,
        ..Default::default()
    };
    let up = scene::contact(&m, true).unwrap();
    assert!(up.entities.is_empty());
    assert_eq!(up.deletions.len(), 1);
    assert_eq!(up.deletions[0].id, "contact_gt/thumb");
    assert_eq!(
        up.deletions[0].r#type,
        scene_entity_deletion::Type::MatchingId as i32
    );
}

#[test]
fn nan_and_missing_and_unknown_are_refused() {
    let mut m = telemetry();
    m.fingers[1].position = Some([0.0, f64::NAN, 0.1].into());
    assert_eq!(
        frames::fingertip_transforms(&m),
        Err(MapError::NonFinite {
            what: "fingers[1].position".into()
        })
    );
    assert!(scene::fingertips(&m).is_err());

    let mut m = telemetry();
    m.fingers[2].position = None;
    assert!(matches!(
        frames::fingertip_transforms(&m),
        Err(MapError::Missing { .. })
    ));
    let mut m = telemetry();
    m.fingers[0].finger = 0;
    assert!(matches!(
        frames::fingertip_transforms(&m),
        Err(MapError::UnknownFinger { value: 0, .. })
    ));

    let contact = pb::ContactFrame {
        finger: pb::Finger::Index as i32,
        status: pb::ContactStatus::InContact as i32,
        point: Some([0.0, 0.0, 0.0].into()),
        normal: Some([f64::NAN, 0.0, 1.0].into()),
        ..Default::default()
    };
    assert!(matches!(
        scene::contact(&contact, false),
        Err(MapError::NonFinite { .. })
    ));
    let zero = pb::ContactFrame {
        normal: Some([0.0, 0.0, 0.0].into()),
        ..contact.clone()
    };
    assert!(matches!(
        scene::contact(&zero, false),
        Err(MapError::Degenerate { .. })
    ));
    let inf_force = pb::ContactFrame {
        normal: Some([0.0, 0.0, 1.0].into()),
        force: f64::INFINITY,
        ..contact
    };
    assert!(scene::contact(&inf_force, false).is_err());

    let object = pb::ObjectState {
        position: Some([0.0, 0.0, 0.1].into()),
        orientation: Some(pb::Quat {
            w: f64::NAN,
            x: 0.0,
            y: 0.0,
            z: 0.0,
        }),
        ..Default::default()
    };
    assert!(frames::object_transform(&object).is_err());
    assert!(scene::object(&object).is_err(), "never drawn unplaced");

    let plan = pb::GraspPlan {
        fingers: vec![pb::FingerPlan {
            finger: pb::Finger::Ring as i32,
            x1: Some([0.0, 0.0, 0.0].into()),
            x2: Some([f64::INFINITY, 0.0, 0.0].into()),
            ..Default::default()
        }],
        ..Default::default()
    };
    assert!(scene::plan(&plan).is_err());
}

#[test]
fn the_object_is_placed_by_its_pose_and_drawn_by_its_name() {
    let m = pb::ObjectState {
        header: header(5),
        name: "baseball".into(),
        position: Some([0.01, 0.07, 0.09].into()),
        orientation: Some(pb::Quat {
            w: 2.0,
            x: 0.0,
            y: 0.0,
            z: 0.0,
        }),
        frame: "palm".into(),
        ..Default::default()
    };
    let t = frames::object_transform(&m).unwrap();
    assert_eq!(
        (t.parent_frame_id.as_str(), t.child_frame_id.as_str()),
        ("palm", "object")
    );
    let q = t.rotation.unwrap();
    assert_eq!([q.w, q.x, q.y, q.z], [1.0, 0.0, 0.0, 0.0], "normalised");
    let tr = t.translation.unwrap();
    assert_eq!([tr.x, tr.y, tr.z], [0.01, 0.07, 0.09]);

    let e = &scene::object(&m).unwrap().entities[0];
    assert_eq!(e.frame_id, "object");
    let d = e.spheres[0].size.unwrap();
    assert!((d.x - 0.0732).abs() < 1e-12);

    assert_eq!(
        scene::object_shape("cuboid"),
        ObjectShape::Box([0.05, 0.05, 0.09])
    );
    assert_eq!(
        scene::object_shape("teapot"),
        ObjectShape::Box([scene::UNKNOWN_OBJECT_SIDE; 3])
    );
    let cube = scene::object(&pb::ObjectState {
        name: "cuboid".into(),
        ..m
    })
    .unwrap();
    let s = cube.entities[0].cubes[0].size.unwrap();
    assert_eq!([s.x, s.y, s.z], [0.05, 0.05, 0.09]);

    // No frame named: the palm.
    let bare = pb::ObjectState {
        position: Some([0.0; 3].into()),
        ..Default::default()
    };
    assert_eq!(
        frames::object_transform(&bare).unwrap().parent_frame_id,
        "palm"
    );
}

#[test]
fn the_plan_draws_both_attractors_of_every_finger() {
    let m = pb::GraspPlan {
        fingers: vec![
            pb::FingerPlan {
                finger: pb::Finger::Index as i32,
                x1: Some([0.01, 0.0, 0.1].into()),
                x2: Some([0.0, 0.0, 0.1].into()),
                ..Default::default()
            },
            pb::FingerPlan {
                finger: pb::Finger::Thumb as i32,
                x1: Some([0.03, 0.0, 0.06].into()),
                x2: Some([0.02, 0.0, 0.07].into()),
                ..Default::default()
            },
        ],
        ..Default::default()
    };
    let e = &scene::plan(&m).unwrap().entities[0];
    assert_eq!(e.spheres.len(), 4);
    let p = e.spheres[2].pose.unwrap().position.unwrap();
    assert_eq!([p.x, p.y, p.z], [0.02, 0.0, 0.07], "thumb's x2");
}

#[test]
fn the_channel_table_matches_what_handsync_record_writes() {
    let keys = Keys::new("left").unwrap();
    let table = channels::passthrough(&keys);
    assert_eq!(table.len(), 4 + 3 * 4);
    for p in &table {
        // `handsync record` names a topic's schema with message_type_of(key).
        assert_eq!(
            message_type_of(&p.topic),
            Some(p.source.type_name()),
            "{}",
            p.topic
        );
        let s = channels::protobuf_schema(p.source.type_name());
        assert_eq!(s.encoding, "protobuf");
        assert_eq!(&*s.data, handsync_proto::FILE_DESCRIPTOR_SET);
    }
    let topics: Vec<&str> = table.iter().map(|p| p.topic.as_str()).collect();
    for want in [
        "handsync/left/joints/state",
        "handsync/left/controller/telemetry",
        "handsync/left/grasp/plan",
        "handsync/left/object/state",
        "handsync/left/debug/contact/ring",
        "handsync/left/contact/thumb",
        "handsync/left/tactile/index/raw",
    ] {
        assert!(topics.contains(&want), "{want}");
    }
    assert!(matches!(
        table
            .iter()
            .find(|p| p.topic.ends_with("debug/contact/index"))
            .unwrap()
            .source,
        Source::GroundTruthContact(pb::Finger::Index)
    ));
}

#[test]
fn stamps_split_into_seconds_and_nanoseconds() {
    let t = stamp(header(12_000_000_345).as_ref()).unwrap();
    assert_eq!((t.sec(), t.nsec()), (12, 345));
    assert!(stamp(header(0).as_ref()).is_none());
    assert!(stamp(None).is_none());
}

#[test]
fn the_throttle_lets_one_event_per_period_and_every_change() {
    let t0 = Instant::now();
    let ms = Duration::from_millis;
    let mut t = Throttle::new(ms(100));
    assert!(t.allow(t0));
    assert!(!t.allow(t0 + ms(50)));
    assert!(t.allow(t0 + ms(100)));
    assert!(!t.allow(t0 + ms(199)));

    let mut c = Throttle::per_second(10.0);
    assert!(c.allow_or_changed(t0, 1));
    assert!(!c.allow_or_changed(t0 + ms(10), 1));
    assert!(c.allow_or_changed(t0 + ms(20), 2), "a change always goes");
    assert!(!c.allow_or_changed(t0 + ms(30), 2));
    assert!(c.allow_or_changed(t0 + ms(120), 2));

    let mut all = Throttle::per_second(0.0);
    assert!(all.allow(t0) && all.allow(t0));
}
