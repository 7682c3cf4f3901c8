//! Property tests of the boundary every bus payload crosses (`decode`: prost decode, then
//! `BusMessage::validate`), for every message type: arbitrary bytes and bit-flipped valid
//! messages never panic; whatever is accepted re-encodes to a message that is accepted again
//! and encodes the same; a joint state with one non-finite number or a wrong size is refused with the
//! field named.

use handsync_bus::{BusMessage, decode};
use handsync_proto::v1 as pb;
use proptest::prelude::*;
use prost::Message;

/// Decode `bytes` as `M`; when accepted, the re-encoded message is accepted again and encodes
/// to the same bytes (compared as bytes: a type without a finiteness check may carry a NaN).
fn accepted_round_trips<M: BusMessage>(bytes: &[u8]) {
    if let Ok(m) = decode::<M>(bytes) {
        let once = m.encode_to_vec();
        let again = decode::<M>(&once).expect("an accepted message re-encodes");
        assert_eq!(again.encode_to_vec(), once);
    }
}

macro_rules! every_message {
    ($f:ident, $bytes:expr) => {{
        let b: &[u8] = $bytes;
        $f::<pb::JointState>(b);
        $f::<pb::TorqueCommand>(b);
        $f::<pb::TactileFrame>(b);
        $f::<pb::ContactFrame>(b);
        $f::<pb::ObjectState>(b);
        $f::<pb::GraspProblem>(b);
        $f::<pb::GraspPlan>(b);
        $f::<pb::TaskGoal>(b);
        $f::<pb::TaskPlan>(b);
        $f::<pb::Demonstration>(b);
        $f::<pb::SegmentationJob>(b);
        $f::<pb::JobProgress>(b);
        $f::<pb::SegmentationResult>(b);
        $f::<pb::ControllerTelemetry>(b);
        $f::<pb::Health>(b);
        $f::<pb::Disturbance>(b);
        $f::<pb::WristProfile>(b);
        $f::<pb::TeacherPhase>(b);
        $f::<pb::LabStatus>(b);
    }};
}

fn joint_state(q: &[f64], qd: &[f64]) -> pb::JointState {
    pb::JointState {
        header: Some(pb::Header {
            sequence: 1,
            stamp_ns: 1,
            source: "sim/main".into(),
            clock: pb::Clock::Sim as i32,
        }),
        position: q.to_vec(),
        velocity: qd.to_vec(),
        measured_torque: vec![0.0; 16],
        wrist_angle: 0.0,
    }
}

fn finite_16() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-10.0..10.0f64, 16)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn arbitrary_bytes_never_panic_and_what_is_accepted_round_trips(
        bytes in prop::collection::vec(any::<u8>(), 0..512)
    ) {
        every_message!(accepted_round_trips, &bytes);
    }

    #[test]
    fn bit_flipped_joint_states_never_panic(
        q in finite_16(),
        qd in finite_16(),
        flips in prop::collection::vec((any::<prop::sample::Index>(), 0u8..8), 1..8),
    ) {
        let mut bytes = joint_state(&q, &qd).encode_to_vec();
        for (at, bit) in flips {
            let i = at.index(bytes.len());
            bytes[i] ^= 1 << bit;
        }
        every_message!(accepted_round_trips, &bytes);
    }

    #[test]
    fn finite_joint_states_of_the_right_size_are_accepted(q in finite_16(), qd in finite_16()) {
        let m = joint_state(&q, &qd);
        prop_assert_eq!(decode::<pb::JointState>(&m.encode_to_vec()).unwrap(), m);
    }

    #[test]
    fn one_non_finite_number_is_refused_with_its_field(
        q in finite_16(),
        at in 0usize..16,
        bad in prop::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
        in_velocity in any::<bool>(),
    ) {
        let (mut pos, mut vel) = (q.clone(), q);
        let field = if in_velocity { vel[at] = bad; "velocity" } else { pos[at] = bad; "position" };
        let why = decode::<pb::JointState>(&joint_state(&pos, &vel).encode_to_vec())
            .unwrap_err()
            .to_string();
        prop_assert!(why.contains(&format!("{field}[{at}]")), "{}", why);
    }

    #[test]
    fn a_wrong_number_of_joints_is_refused(n in (0usize..40).prop_filter("not 16", |n| *n != 16)) {
        let q = vec![0.1; n];
        let why = decode::<pb::JointState>(&joint_state(&q, &[0.0; 16]).encode_to_vec())
            .unwrap_err()
            .to_string();
        prop_assert!(why.contains("position"), "{}", why);
    }
}
