//! The real `handsync-tactile` binary on an isolated loopback session: joint state and raw
//! tactile frames in; contact frames out per finger, IN_CONTACT with a palm-frame normal close to
//! the truth for a pressed finger, NO_CONTACT for an idle one, nothing for an out-of-range frame;
//! SIGTERM stops it with exit status 0.

use std::time::Duration;

use handsync_bus::testing::{ServiceProcess, free_port, listening_peer, wait_until};
use handsync_bus::{FINGERS, Keys};
use handsync_hand::biotac::{BiotacContact, BiotacModel, BiotacParams};
use handsync_hand::{Finger as HandFinger, HandModel};
use handsync_proto::v1::{ContactFrame, ContactStatus, Finger, Header, JointState, TactileFrame};
use nalgebra::{SVector, Vector3};
use prost::Message;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn publishes_contact_frames_per_finger() {
    let (session, endpoint) = listening_peer().await.unwrap();
    let hand_name = format!("tactiletest{}", std::process::id());
    let keys = Keys::new(&hand_name).unwrap();
    let mut tactile = ServiceProcess::spawn(
        ServiceProcess::command(env!("CARGO_BIN_EXE_handsync-tactile"))
            .args(["--hand", &hand_name, "--connect", &endpoint])
            .args([
                "--listen",
                &format!("tcp/127.0.0.1:{}", free_port().unwrap()),
            ])
            .env("RUST_LOG", "warn"),
    )
    .unwrap();

    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel::<ContactFrame>();
    let _sub = session
        .declare_subscriber(keys.contact_all())
        .callback(move |s| {
            if let Ok(m) = ContactFrame::decode(&*s.payload().to_bytes()) {
                let _ = tx.send(m);
            }
        })
        .await
        .unwrap();

    let hand = HandModel::allegro_left();
    let q = [
        0.0, 0.4, 0.3, 0.2, 0.0, 0.3, 0.3, 0.3, 0.0, 0.3, 0.3, 0.3, 0.8, 0.2, 0.3, 0.3,
    ];
    let q_index = HandModel::finger_joints(&SVector::from(q), HandFinger::Index);
    let capsule = hand.fingertip_capsule(HandFinger::Index);
    let mut sensor = BiotacModel::new(capsule, Vector3::x(), BiotacParams::default(), 5);
    let n_tip = Vector3::new(1.0, 0.3, 0.0).normalize();
    let truth = hand.fingertip_pose(HandFinger::Index, &q_index).rotation * n_tip;
    let rest = sensor.expected(None).unwrap();

    let header = || {
        Some(Header {
            stamp_ns: 1,
            ..Default::default()
        })
    };
    let joints = JointState {
        header: header(),
        position: q.to_vec(),
        velocity: vec![0.0; 16],
        ..Default::default()
    }
    .encode_to_vec();
    let frame = |finger: Finger, electrodes: [f64; 19], pressure: f64| {
        TactileFrame {
            header: header(),
            finger: finger as i32,
            electrodes: electrodes.to_vec(),
            pressure,
            synthetic: true,
        }
        .encode_to_vec()
    };
    let mut out_of_range = rest.electrodes;
    out_of_range[2] = 9000.0;

    let mut seen_contact = None;
    let mut seen_no_contact = false;
    let mut ring_frames = 0;
    let result = wait_until(Duration::from_secs(20), async || {
        session
            .put(keys.joints_state(), joints.clone())
            .await
            .unwrap();
        let pressed = sensor
            .read(Some(&BiotacContact {
                point: capsule.center + n_tip * capsule.radius,
                normal: n_tip,
                force: -n_tip * 1.5,
            }))
            .unwrap();
        let frames = [
            (
                FINGERS[0],
                frame(Finger::Index, pressed.electrodes, pressed.pressure),
            ),
            (
                FINGERS[1],
                frame(Finger::Middle, rest.electrodes, rest.pressure),
            ),
            (FINGERS[2], frame(Finger::Ring, out_of_range, rest.pressure)),
        ];
        for (f, bytes) in frames {
            session.put(keys.tactile_raw(f), bytes).await.unwrap();
        }
        while let Ok(m) = rx.try_recv() {
            match (
                Finger::try_from(m.finger),
                ContactStatus::try_from(m.status),
            ) {
                (Ok(Finger::Index), Ok(ContactStatus::InContact)) => seen_contact = Some(m),
                (Ok(Finger::Middle), Ok(ContactStatus::NoContact)) => {
                    assert!(m.normal.is_none());
                    seen_no_contact = true;
                }
                (Ok(Finger::Ring), _) => ring_frames += 1,
                _ => {}
            }
        }
        seen_contact.is_some() && seen_no_contact
    })
    .await;
    assert!(
        result.is_ok(),
        "no IN_CONTACT/NO_CONTACT frames within 20 s"
    );
    assert_eq!(ring_frames, 0, "an out-of-range frame was published");
    let c = seen_contact.unwrap();
    assert_eq!(c.frame, "palm");
    let n = c.normal.unwrap();
    let n = Vector3::new(n.x, n.y, n.z);
    let t = c.tangent.unwrap();
    let t = Vector3::new(t.x, t.y, t.z);
    assert!((n.norm() - 1.0).abs() < 1e-6 && n.dot(&t).abs() < 1e-6);
    let err = n.angle(&truth).to_degrees();
    assert!(err < 20.0, "palm-frame normal {err:.1}° off");

    let status = tactile
        .terminate(Duration::from_secs(5))
        .await
        .expect("exits within 5 s of SIGTERM");
    assert!(status.success(), "{status}");
}
