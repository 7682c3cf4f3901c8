//! The command publisher: a plain thread woken by the loop's `unpark`, which encodes the
//! latest command and publishes it (Qos::Control). All bus I/O of the command path is here.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use handsync_bus::{SlotReader, TypedPublisher};
use handsync_controller::CommandOut;
use handsync_proto::v1 as pb;

use crate::convert::control_mode;

/// Publishes each new command until `stop`; `spin`: polls for it instead of sleeping until
/// the loop's `unpark`.
pub fn run(
    publisher: TypedPublisher<pb::TorqueCommand>,
    mut commands: SlotReader<CommandOut>,
    limits: [f64; 16],
    runtime: tokio::runtime::Handle,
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
        if !fresh {
            continue;
        }
        // Third check at the wire: never publish beyond the model's limits.
        let torque = cmd
            .torque
            .iter()
            .zip(limits)
            .map(|(t, l)| if t.is_finite() { t.clamp(-l, l) } else { 0.0 })
            .collect();
        let msg = pb::TorqueCommand {
            header: None,
            torque,
            state_sequence: cmd.state_sequence,
            mode: control_mode(cmd.mode) as i32,
        };
        if let Err(e) = runtime.block_on(publisher.put(msg)) {
            tracing::debug!("torque command publish failed: {e}");
        }
    }
}
