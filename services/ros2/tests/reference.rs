//! The codec against bytes nobody here wrote: CDR payloads serialized by CycloneDDS's own
//! Python IDL serializer (PyPI `cyclonedds` 11.0.1) from the ROS 2 message definitions as IDL
//! structs with their DDS type names: `tests/fixtures/gen_cdr.py` produced the hex below
//! (rerun it to check). Each must decode to the message the script built, and the encoder
//! must produce the same bytes.

use handsync_ros2::msgs::{
    Float64MultiArray, Header, JointState, MultiArrayDimension, Quaternion, RosMessage, TfMessage,
    Time, TransformStamped, Vector3, WrenchStamped,
};

fn hex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

const JOINT_STATE: &str = "0001000000f1536515cd5b070500000070616c6d0000000003000000080000006a6f696e74303000080000006a6f696e74313000070000006a6f696e74320000030000009a9999999999b93f9a9999999999c9bf0000000000000c400300000000000000000000000000f03f0000000000000040000000000000084000000000";
const FLOAT64_MULTI_ARRAY: &str = "0001000001000000070000006a6f696e7473000003000000030000000000000003000000000000000000f83f00000000000002c0fca9f1d24d62503f";
const WRENCH_STAMPED: &str = "0001000007000000080000001000000066696e6765727469705f696e6465780000000000000000000000f03f00000000000000400000000000000840000000000000e0bf0000000000000000000000000000d03f";
const TF_MESSAGE: &str = "000100000200000001000000020000000500000070616c6d00000000070000006f626a6563740000000000000000000000000000b81e85eb51b8ae3f0ad7a3703d0ab73f000000000000000000000000000000000000000000000000000000000000f03f01000000020000000500000070616c6d000000000d00000066696e6765727469705f746800000000b81e85eb51b89e3f7b14ae47e17a94bfb81e85eb51b8ae3f000000000000e03f000000000000e03f000000000000e03f000000000000e03f";

fn check<M: RosMessage + PartialEq + std::fmt::Debug>(bytes: &str, want: M) {
    let bytes = hex(bytes);
    assert_eq!(&bytes[..4], &[0x00, 0x01, 0x00, 0x00], "CDR_LE header");
    assert_eq!(
        M::from_cdr(&bytes).unwrap(),
        want,
        "decode of {}",
        M::ROS_TYPE
    );
    assert_eq!(want.to_cdr(), bytes, "encode of {}", M::ROS_TYPE);
}

fn v(x: f64, y: f64, z: f64) -> Vector3 {
    Vector3 { x, y, z }
}

#[test]
fn joint_state_from_cyclonedds() {
    check(
        JOINT_STATE,
        JointState {
            header: Header {
                stamp: Time {
                    sec: 1_700_000_000,
                    nanosec: 123_456_789,
                },
                frame_id: "palm".into(),
            },
            name: vec!["joint00".into(), "joint10".into(), "joint2".into()],
            position: vec![0.1, -0.2, 3.5],
            velocity: vec![1.0, 2.0, 3.0],
            effort: vec![],
        },
    );
}

#[test]
fn float64_multi_array_from_cyclonedds() {
    check(
        FLOAT64_MULTI_ARRAY,
        Float64MultiArray {
            dim: vec![MultiArrayDimension {
                label: "joints".into(),
                size: 3,
                stride: 3,
            }],
            data_offset: 0,
            data: vec![1.5, -2.25, 1e-3],
        },
    );
}

#[test]
fn wrench_stamped_from_cyclonedds() {
    check(
        WRENCH_STAMPED,
        WrenchStamped {
            header: Header {
                stamp: Time { sec: 7, nanosec: 8 },
                frame_id: "fingertip_index".into(),
            },
            force: v(1.0, 2.0, 3.0),
            torque: v(-0.5, 0.0, 0.25),
        },
    );
}

#[test]
fn tf_message_from_cyclonedds() {
    let header = Header {
        stamp: Time { sec: 1, nanosec: 2 },
        frame_id: "palm".into(),
    };
    check(
        TF_MESSAGE,
        TfMessage {
            transforms: vec![
                TransformStamped {
                    header: header.clone(),
                    child_frame_id: "object".into(),
                    translation: v(0.0, 0.06, 0.09),
                    rotation: Quaternion::default(),
                },
                TransformStamped {
                    header,
                    child_frame_id: "fingertip_th".into(),
                    translation: v(0.03, -0.02, 0.06),
                    rotation: Quaternion {
                        x: 0.5,
                        y: 0.5,
                        z: 0.5,
                        w: 0.5,
                    },
                },
            ],
        },
    );
}
