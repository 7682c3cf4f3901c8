//! The command on the wire: clamped once more to the model's limits, encoded and published
//! (Qos::Control). The publisher thread of the state and timer triggers, and the direct publish
//! of the callback trigger's bus thread.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use handsync_bus::{SlotReader, TypedPublisher};
use handsync_controller::{CommandOut, HAND_JOINTS};
use handsync_proto::v1 as pb;

use crate::convert::control_mode;

/// Publishes `cmd`; third check at the wire: never beyond the model's limits, never non-finite.
pub fn publish(
    publisher: &TypedPublisher<pb::TorqueCommand>,
    cmd: &CommandOut,
    limits: &[f64; HAND_JOINTS],
) {
    let torque = cmd
        .torque
        .iter()
        .zip(limits)
        .map(|(t, &l)| if t.is_finite() { t.clamp(-l, l) } else { 0.0 })
        .collect();
    let msg = pb::TorqueCommand {
        header: None,
        torque,
        state_sequence: cmd.state_sequence,
        mode: control_mode(cmd.mode) as i32,
    };
    if let Err(e) = publisher.put_wait(msg) {
        tracing::debug!("torque command publish failed: {e}");
    }
}

/// The publisher thread: publishes each new command until `stop`; `spin`: polls for it
/// instead of sleeping until the loop's `unpark`.
pub fn run(
    publisher: Arc<TypedPublisher<pb::TorqueCommand>>,
    mut commands: SlotReader<CommandOut>,
    limits: [f64; HAND_JOINTS],
    stop: Arc<AtomicBool>,
    spin: bool,
) {
    while !stop.load(Ordering::Acquire) {
        if spin {
            while !commands.is_fresh() && !stop.load(Ordering::Relaxed) {
                std::hint::spin_loop();
            }
        } else {
            std::thread::park_timeout(std::time::Duration::from_millis(50));
        }
        let (cmd, fresh) = commands.read();
        if fresh {
            publish(&publisher, &cmd, &limits);
        }
    }
}
