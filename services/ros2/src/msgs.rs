//! The ROS 2 messages handsync exchanges, as plain structs with their CDR encoding
//! ([`crate::cdr`]): field order and types exactly as the `.msg` definitions of `rosidl`
//! (Humble … Rolling; these four have not changed since Foxy).
//!
//! Each type has its ROS name (`sensor_msgs/msg/JointState`, what `ros2 topic` shows) and its
//! DDS type name (`sensor_msgs::msg::dds_::JointState_`, what goes into DDS discovery and what
//! zenoh-plugin-ros2dds announces).

use crate::cdr::{Reader, Writer};
use crate::error::CdrError;

/// A ROS 2 message with a CDR encoding.
pub trait RosMessage: Sized {
    /// The ROS type name, e.g. `sensor_msgs/msg/JointState`.
    const ROS_TYPE: &'static str;
    /// The DDS type name, e.g. `sensor_msgs::msg::dds_::JointState_`.
    const DDS_TYPE: &'static str;
    /// Appends the fields (no header).
    fn write(&self, w: &mut Writer);
    /// Reads the fields (no header).
    fn read(r: &mut Reader<'_>) -> Result<Self, CdrError>;

    /// The CDR payload (little-endian, header included).
    fn to_cdr(&self) -> Vec<u8> {
        let mut w = Writer::new();
        self.write(&mut w);
        w.finish()
    }

    /// Decodes a CDR payload (header included; either byte order); trailing bytes beyond
    /// padding are an error.
    fn from_cdr(payload: &[u8]) -> Result<Self, CdrError> {
        let mut r = Reader::new(payload)?;
        let m = Self::read(&mut r)?;
        r.finish(Self::ROS_TYPE)?;
        Ok(m)
    }
}

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds (ROS time; the epoch is the clock's).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds within the second, 0 … 999 999 999.
    pub nanosec: u32,
}

impl Time {
    /// A stamp from nanoseconds since the epoch (saturating at `i32::MAX` seconds, 2038).
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: i32::try_from(ns / 1_000_000_000).unwrap_or(i32::MAX),
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Nanoseconds since the epoch; `None` for a stamp before it or with nanosec ≥ 1 s.
    pub fn to_ns(self) -> Option<u64> {
        if self.nanosec >= 1_000_000_000 {
            return None;
        }
        let sec = u64::try_from(self.sec).ok()?;
        Some(sec * 1_000_000_000 + u64::from(self.nanosec))
    }

    fn write(&self, w: &mut Writer) {
        w.i32(self.sec);
        w.u32(self.nanosec);
    }

    fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Self {
            sec: r.i32("stamp.sec")?,
            nanosec: r.u32("stamp.nanosec")?,
        })
    }
}

/// `std_msgs/msg/Header`: stamp and frame.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Header {
    /// When the data was taken.
    pub stamp: Time,
    /// The coordinate frame, e.g. `palm`.
    pub frame_id: String,
}

impl Header {
    fn write(&self, w: &mut Writer) {
        self.stamp.write(w);
        w.string(&self.frame_id);
    }

    fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Self {
            stamp: Time::read(r)?,
            frame_id: r.string("header.frame_id")?,
        })
    }
}

/// `sensor_msgs/msg/JointState`: per named joint, position (rad), velocity (rad/s) and effort
/// (N·m); `velocity` and `effort` may be empty.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointState {
    /// Stamp and frame.
    pub header: Header,
    /// Joint names, one per value.
    pub name: Vec<String>,
    /// Positions, rad.
    pub position: Vec<f64>,
    /// Velocities, rad/s.
    pub velocity: Vec<f64>,
    /// Efforts, N·m.
    pub effort: Vec<f64>,
}

impl RosMessage for JointState {
    const ROS_TYPE: &'static str = "sensor_msgs/msg/JointState";
    const DDS_TYPE: &'static str = "sensor_msgs::msg::dds_::JointState_";

    fn write(&self, w: &mut Writer) {
        self.header.write(w);
        w.strings(&self.name);
        w.f64s(&self.position);
        w.f64s(&self.velocity);
        w.f64s(&self.effort);
    }

    fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Self {
            header: Header::read(r)?,
            name: r.strings("name")?,
            position: r.f64s("position")?,
            velocity: r.f64s("velocity")?,
            effort: r.f64s("effort")?,
        })
    }
}

/// `std_msgs/msg/MultiArrayDimension`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MultiArrayDimension {
    /// The dimension's name.
    pub label: String,
    /// Its size.
    pub size: u32,
    /// Its stride.
    pub stride: u32,
}

/// `std_msgs/msg/Float64MultiArray`: the command type of `ros2_controllers`'
/// `JointGroupEffortController` (one value per controller joint, in its `joints` order).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Float64MultiArray {
    /// `layout.dim` (the controllers leave it empty).
    pub dim: Vec<MultiArrayDimension>,
    /// `layout.data_offset`.
    pub data_offset: u32,
    /// The values.
    pub data: Vec<f64>,
}

impl RosMessage for Float64MultiArray {
    const ROS_TYPE: &'static str = "std_msgs/msg/Float64MultiArray";
    const DDS_TYPE: &'static str = "std_msgs::msg::dds_::Float64MultiArray_";

    fn write(&self, w: &mut Writer) {
        w.count(self.dim.len());
        for d in &self.dim {
            w.string(&d.label);
            w.u32(d.size);
            w.u32(d.stride);
        }
        w.u32(self.data_offset);
        w.f64s(&self.data);
    }

    fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        let n = r.count("layout.dim", 12)?;
        let dim = (0..n)
            .map(|_| {
                Ok(MultiArrayDimension {
                    label: r.string("layout.dim.label")?,
                    size: r.u32("layout.dim.size")?,
                    stride: r.u32("layout.dim.stride")?,
                })
            })
            .collect::<Result<_, CdrError>>()?;
        Ok(Self {
            dim,
            data_offset: r.u32("layout.data_offset")?,
            data: r.f64s("data")?,
        })
    }
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl Vector3 {
    fn write(&self, w: &mut Writer) {
        w.f64(self.x);
        w.f64(self.y);
        w.f64(self.z);
    }

    fn read(r: &mut Reader<'_>, what: &'static str) -> Result<Self, CdrError> {
        Ok(Self {
            x: r.f64(what)?,
            y: r.f64(what)?,
            z: r.f64(what)?,
        })
    }
}

/// `geometry_msgs/msg/Quaternion` (x, y, z, w: ROS's order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    /// The identity (ROS's own default is also w = 1).
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/msg/WrenchStamped`: a force (N) and torque (N·m) in `header.frame_id`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WrenchStamped {
    /// Stamp and frame.
    pub header: Header,
    /// Force, N.
    pub force: Vector3,
    /// Torque, N·m.
    pub torque: Vector3,
}

impl RosMessage for WrenchStamped {
    const ROS_TYPE: &'static str = "geometry_msgs/msg/WrenchStamped";
    const DDS_TYPE: &'static str = "geometry_msgs::msg::dds_::WrenchStamped_";

    fn write(&self, w: &mut Writer) {
        self.header.write(w);
        self.force.write(w);
        self.torque.write(w);
    }

    fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Self {
            header: Header::read(r)?,
            force: Vector3::read(r, "wrench.force")?,
            torque: Vector3::read(r, "wrench.torque")?,
        })
    }
}

/// `geometry_msgs/msg/TransformStamped`: `child_frame_id`'s pose in `header.frame_id`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TransformStamped {
    /// Stamp and parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// Translation, m.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

impl TransformStamped {
    fn write(&self, w: &mut Writer) {
        self.header.write(w);
        w.string(&self.child_frame_id);
        self.translation.write(w);
        w.f64(self.rotation.x);
        w.f64(self.rotation.y);
        w.f64(self.rotation.z);
        w.f64(self.rotation.w);
    }

    fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        Ok(Self {
            header: Header::read(r)?,
            child_frame_id: r.string("child_frame_id")?,
            translation: Vector3::read(r, "transform.translation")?,
            rotation: Quaternion {
                x: r.f64("transform.rotation")?,
                y: r.f64("transform.rotation")?,
                z: r.f64("transform.rotation")?,
                w: r.f64("transform.rotation")?,
            },
        })
    }
}

/// `tf2_msgs/msg/TFMessage`: what `/tf` carries.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

impl RosMessage for TfMessage {
    const ROS_TYPE: &'static str = "tf2_msgs/msg/TFMessage";
    const DDS_TYPE: &'static str = "tf2_msgs::msg::dds_::TFMessage_";

    fn write(&self, w: &mut Writer) {
        w.count(self.transforms.len());
        for t in &self.transforms {
            t.write(w);
        }
    }

    fn read(r: &mut Reader<'_>) -> Result<Self, CdrError> {
        // Header (≥ 12 bytes) + child frame (≥ 4) + 7 doubles.
        let n = r.count("transforms", 72)?;
        let transforms = (0..n)
            .map(|_| TransformStamped::read(r))
            .collect::<Result<_, _>>()?;
        Ok(Self { transforms })
    }
}
