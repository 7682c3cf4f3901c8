//! The CDR codec: byte layouts worked out by hand from the CDR rules (encapsulation header,
//! alignment counted after it, NUL-counted strings), round trips, and refusal of malformed
//! payloads without a panic.

use handsync_ros2::CdrError;
use handsync_ros2::msgs::{
    Float64MultiArray, Header, JointState, MultiArrayDimension, Quaternion, RosMessage, TfMessage,
    Time, TransformStamped, Vector3, WrenchStamped,
};
use proptest::prelude::*;

/// A JointState with one joint, laid out by hand:
/// header (sec 1, nanosec 2, frame "a"), name ["j"], position [0.5], velocity [], effort [].
fn one_joint_bytes() -> Vec<u8> {
    let mut b = vec![0x00, 0x01, 0x00, 0x00]; // CDR_LE
    b.extend(1i32.to_le_bytes()); // body 0: stamp.sec
    b.extend(2u32.to_le_bytes()); // 4: stamp.nanosec
    b.extend(2u32.to_le_bytes()); // 8: frame_id length incl. NUL
    b.extend(b"a\0"); // 12..14
    b.extend([0, 0]); // 14: pad to 16
    b.extend(1u32.to_le_bytes()); // 16: name count
    b.extend(2u32.to_le_bytes()); // 20: "j" length
    b.extend(b"j\0"); // 24..26
    b.extend([0, 0]); // 26: pad to 28
    b.extend(1u32.to_le_bytes()); // 28: position count, ends at 32 (8-aligned: no padding)
    b.extend(0.5f64.to_le_bytes()); // 32..40
    b.extend(0u32.to_le_bytes()); // 40: velocity count
    b.extend(0u32.to_le_bytes()); // 44: effort count
    b
}

fn one_joint() -> JointState {
    JointState {
        header: Header {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: "a".into(),
        },
        name: vec!["j".into()],
        position: vec![0.5],
        velocity: vec![],
        effort: vec![],
    }
}

#[test]
fn joint_state_matches_the_hand_layout() {
    assert_eq!(one_joint().to_cdr(), one_joint_bytes());
    assert_eq!(
        JointState::from_cdr(&one_joint_bytes()).unwrap(),
        one_joint()
    );
}

#[test]
fn doubles_are_aligned_after_the_header_not_from_the_buffer_start() {
    // Empty frame: its length 1 at body 8..12 and the NUL end at 13; the name count aligns
    // to 16; "abcd" (length 5) ends at 29; the position count aligns to 32..36; the double
    // aligns to 40 (8-aligned in the body; 44 from the buffer start, which is not).
    let js = JointState {
        name: vec!["abcd".into()],
        position: vec![1.0],
        ..Default::default()
    };
    let b = js.to_cdr();
    let body = &b[4..];
    assert_eq!(&body[16..20], &1u32.to_le_bytes(), "name count at 16");
    assert_eq!(&body[20..24], &5u32.to_le_bytes());
    assert_eq!(&body[24..29], b"abcd\0");
    assert_eq!(&body[32..36], &1u32.to_le_bytes(), "position count at 32");
    assert_eq!(&body[36..40], &[0, 0, 0, 0], "padding to the double");
    assert_eq!(
        &body[40..48],
        &1.0f64.to_le_bytes(),
        "double at 40, 8-aligned"
    );
    assert_eq!(body.len(), 56);
}

#[test]
fn float64_multi_array_layout() {
    let m = Float64MultiArray {
        dim: vec![],
        data_offset: 0,
        data: vec![1.5, -2.0],
    };
    let mut want = vec![0x00, 0x01, 0x00, 0x00];
    want.extend(0u32.to_le_bytes()); // 0: dim count
    want.extend(0u32.to_le_bytes()); // 4: data_offset
    want.extend(2u32.to_le_bytes()); // 8: data count, ends at 12
    want.extend([0, 0, 0, 0]); // pad to 16
    want.extend(1.5f64.to_le_bytes());
    want.extend((-2.0f64).to_le_bytes());
    assert_eq!(m.to_cdr(), want);
    assert_eq!(Float64MultiArray::from_cdr(&want).unwrap(), m);
}

#[test]
fn big_endian_payloads_decode() {
    let mut b = vec![0x00, 0x00, 0x00, 0x00]; // CDR_BE
    b.extend(0u32.to_be_bytes());
    b.extend(7u32.to_be_bytes());
    b.extend(1u32.to_be_bytes());
    b.extend([0, 0, 0, 0]);
    b.extend(3.25f64.to_be_bytes());
    let m = Float64MultiArray::from_cdr(&b).unwrap();
    assert_eq!(m.data_offset, 7);
    assert_eq!(m.data, vec![3.25]);
}

#[test]
fn malformed_payloads_are_errors() {
    let good = one_joint_bytes();
    // Every truncation is refused (not a panic, not a shorter message).
    for n in 0..good.len() - 3 {
        assert!(
            JointState::from_cdr(&good[..n]).is_err(),
            "a {n}-byte prefix decoded"
        );
    }
    // Not plain CDR (XCDR2 little-endian, 00 07).
    let mut x = good.clone();
    x[1] = 0x07;
    assert_eq!(
        JointState::from_cdr(&x),
        Err(CdrError::Encapsulation([0x00, 0x07]))
    );
    // A string without its NUL.
    let mut x = good.clone();
    x[4 + 13] = b'!';
    assert!(matches!(
        JointState::from_cdr(&x),
        Err(CdrError::NotTerminated { .. })
    ));
    // A count far beyond the payload: refused before allocating.
    let mut x = good.clone();
    x[4 + 28..4 + 32].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(matches!(
        JointState::from_cdr(&x),
        Err(CdrError::BadLength { .. })
    ));
    // Trailing bytes beyond padding: another type.
    let mut x = good;
    x.extend([0; 8]);
    assert!(matches!(
        JointState::from_cdr(&x),
        Err(CdrError::Trailing { .. })
    ));
}

#[test]
fn wrench_and_tf_round_trip() {
    let w = WrenchStamped {
        header: Header {
            stamp: Time { sec: 5, nanosec: 6 },
            frame_id: "fingertip_index".into(),
        },
        force: Vector3 {
            x: 1.0,
            y: 2.0,
            z: 3.0,
        },
        torque: Vector3 {
            x: -1.0,
            y: 0.0,
            z: 0.5,
        },
    };
    let b = w.to_cdr();
    // header: 8 + 4 + 16 ("fingertip_index\0") = 28, pad to 32, 6 doubles.
    assert_eq!(b.len(), 4 + 32 + 48);
    assert_eq!(WrenchStamped::from_cdr(&b).unwrap(), w);

    let t = TfMessage {
        transforms: vec![
            TransformStamped {
                header: Header {
                    stamp: Time { sec: 1, nanosec: 0 },
                    frame_id: "palm".into(),
                },
                child_frame_id: "object".into(),
                translation: Vector3 {
                    x: 0.0,
                    y: 0.06,
                    z: 0.09,
                },
                rotation: Quaternion::default(),
            },
            TransformStamped {
                child_frame_id: "fingertip_thumb".into(),
                ..Default::default()
            },
        ],
    };
    assert_eq!(TfMessage::from_cdr(&t.to_cdr()).unwrap(), t);
}

proptest! {
    #[test]
    fn joint_states_round_trip(
        sec in any::<i32>(), nanosec in any::<u32>(),
        frame in "[a-z_]{0,12}",
        names in prop::collection::vec("[a-z0-9_]{0,9}", 0..20),
        p in prop::collection::vec(-10.0f64..10.0, 0..20),
        v in prop::collection::vec(-10.0f64..10.0, 0..20),
        e in prop::collection::vec(-10.0f64..10.0, 0..20),
    ) {
        let js = JointState {
            header: Header { stamp: Time { sec, nanosec }, frame_id: frame },
            name: names, position: p, velocity: v, effort: e,
        };
        prop_assert_eq!(JointState::from_cdr(&js.to_cdr()).unwrap(), js);
    }

    #[test]
    fn multi_arrays_round_trip(
        dims in prop::collection::vec(("[a-z]{0,7}", any::<u32>(), any::<u32>()), 0..4),
        off in any::<u32>(),
        data in prop::collection::vec(any::<f64>().prop_filter("NaN ≠ NaN", |x| !x.is_nan()), 0..40),
    ) {
        let m = Float64MultiArray {
            dim: dims.into_iter().map(|(label, size, stride)| MultiArrayDimension { label, size, stride }).collect(),
            data_offset: off, data,
        };
        prop_assert_eq!(Float64MultiArray::from_cdr(&m.to_cdr()).unwrap(), m);
    }

    #[test]
    fn garbage_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let _ = JointState::from_cdr(&bytes);
        let _ = Float64MultiArray::from_cdr(&bytes);
        let _ = TfMessage::from_cdr(&bytes);
        let _ = WrenchStamped::from_cdr(&bytes);
    }
}
