//! handsync and ROS 2 through zenoh's ROS 2 bridge (`zenoh-plugin-ros2dds` 1.10, as the
//! router's plugin or the standalone `zenoh-bridge-ros2dds`).
//!
//! The bridge routes each ROS 2 topic to the zenoh key of the same name without its leading
//! `/` (prefixed by the bridge's `namespace` when it has one: [`topic_key`]) and forwards the
//! DDS samples unchanged: CDR with its encapsulation header. This crate is what
//! `handsync-ros2` needs on top of that, as pure functions:
//! - [`cdr`]: plain CDR (XCDR1) encoding and decoding;
//! - [`msgs`]: the ROS 2 messages handsync exchanges (`sensor_msgs/msg/JointState`,
//!   `std_msgs/msg/Float64MultiArray`, `geometry_msgs/msg/WrenchStamped`,
//!   `tf2_msgs/msg/TFMessage`);
//! - [`frames`]: handsync's contacts as `WrenchStamped`, its object and fingertips as `/tf`;
//! - [`mapping`]: Allegro joint names (`joint00` … `joint33`, optional prefix) ↔ handsync's
//!   joint order, by name.
//!
//! No zenoh, tokio or command line here: those are the binary's (feature `service`). A payload
//! that does not decode or a message the mapping refuses is a [`MapError`]: the service counts
//! it, logs it and drops it.

#![warn(missing_docs)]

pub mod cdr;
mod error;
pub mod frames;
pub mod mapping;
pub mod msgs;

pub use error::{CdrError, MapError};
pub use mapping::{FingerOrder, JointMap, TorqueLimits};

/// The ROS topic `allegro_hand_ros2`'s `joint_state_broadcaster` publishes on.
pub const JOINT_STATES_TOPIC: &str = "/joint_states";

/// The default name of the `effort_controllers/JointGroupEffortController` that takes
/// handsync's torques (its topic is `/<name>/commands`). It must match the controller the
/// user's `ros2_controllers.yaml` declares.
pub const DEFAULT_CONTROLLER: &str = "allegro_hand_effort_controller";

/// The command topic of controller `name`: `/<name>/commands`.
pub fn commands_topic(controller: &str) -> Result<String, MapError> {
    check_ros_name(controller, "controller name")?;
    Ok(format!("/{}/commands", controller.trim_matches('/')))
}

fn check_ros_name(name: &str, what: &str) -> Result<(), MapError> {
    let bad = name.trim_matches('/').is_empty()
        || name.contains("//")
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/' || c == '~');
    if bad {
        return Err(MapError::Config(format!(
            "{what} {name:?} is not a ROS 2 name (letters, digits, '_' and '/')"
        )));
    }
    Ok(())
}

/// The zenoh key zenoh-plugin-ros2dds routes ROS topic `topic` to: the topic without its
/// leading `/`, under `namespace` (the bridge's `namespace` setting, `/` for none) without its
/// own. `/joint_states` → `joint_states`; with namespace `/bot1` → `bot1/joint_states`.
pub fn topic_key(namespace: &str, topic: &str) -> Result<String, MapError> {
    check_ros_name(topic, "topic")?;
    let topic = topic.trim_start_matches('/');
    let ns = namespace.trim_matches('/');
    if ns.is_empty() {
        return Ok(topic.to_string());
    }
    check_ros_name(namespace, "namespace")?;
    Ok(format!("{ns}/{topic}"))
}

/// The ROS topic of the transforms ([`frames`]).
pub const TF_TOPIC: &str = "/tf";

/// The ROS topic of one finger's contact wrench:
/// `/handsync_ros2/<hand>/contact/<finger>/wrench`. Not `/handsync/...`: its zenoh key would
/// fall under handsync's own `handsync/<hand>/**`, where every payload is handsync protobuf.
pub fn wrench_topic(hand: &str, finger: handsync_proto::v1::Finger) -> Result<String, MapError> {
    let topic = format!(
        "/handsync_ros2/{hand}/contact/{}/wrench",
        handsync_bus::finger_chunk(finger)
    );
    check_ros_name(&topic, "topic")?;
    Ok(topic)
}
