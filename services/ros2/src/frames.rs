//! handsync's contacts, object and fingertips as the ROS messages RViz and Foxglove draw.
//!
//! Every handsync vector is in the palm frame ([`PALM_FRAME`]) unless its message names
//! another.
//! - [`contact_wrench`]: a [`pb::ContactFrame`] as `geometry_msgs/msg/WrenchStamped` in the
//!   contact's frame: force = `force · n̂` (N; n̂ points toward the object, so this is the force
//!   the fingertip applies to it), torque zero (a point contact carries none). The contact
//!   point itself travels on `/tf` as `contact_<finger>` ([`contact_transform`]).
//! - [`object_transform`]: `<frame>` → `object` from [`pb::ObjectState`].
//! - [`fingertip_transforms`]: palm → `fingertip_<finger>` from [`pb::ControllerTelemetry`]
//!   (identity rotation: handsync carries no fingertip orientation).
//!
//! A message with a NaN, a missing vector or an unknown finger is refused whole.

use crate::error::MapError;
use crate::msgs::{Header, Quaternion, TfMessage, Time, TransformStamped, Vector3, WrenchStamped};
use handsync_proto::v1 as pb;

pub use handsync_bus::{OBJECT_FRAME, PALM_FRAME, contact_frame, fingertip_frame};

fn header(h: Option<&pb::Header>, frame: &str) -> Header {
    Header {
        stamp: Time::from_ns(h.map_or(0, |h| h.stamp_ns)),
        frame_id: handsync_bus::frame_or_palm(frame).to_string(),
    }
}

fn finger(v: i32) -> Result<pb::Finger, MapError> {
    pb::Finger::named(v).ok_or(MapError::UnknownFinger(v))
}

fn vector(v: Option<&pb::Vec3>, what: &'static str) -> Result<Vector3, MapError> {
    let v = v.ok_or(MapError::Missing(what))?;
    for (index, value) in [v.x, v.y, v.z].into_iter().enumerate() {
        if !value.is_finite() {
            return Err(MapError::NonFinite { what, index, value });
        }
    }
    Ok(Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    })
}

/// The finger and the wrench of one contact (in the contact message's frame).
pub fn contact_wrench(c: &pb::ContactFrame) -> Result<(pb::Finger, WrenchStamped), MapError> {
    let f = finger(c.finger)?;
    let n = vector(c.normal.as_ref(), "normal")?;
    if !c.force.is_finite() {
        return Err(MapError::NonFinite {
            what: "force",
            index: 0,
            value: c.force,
        });
    }
    Ok((
        f,
        WrenchStamped {
            header: header(c.header.as_ref(), &c.frame),
            force: Vector3 {
                x: c.force * n.x,
                y: c.force * n.y,
                z: c.force * n.z,
            },
            torque: Vector3::default(),
        },
    ))
}

/// `<frame>` → `contact_<finger>` at the contact point (identity rotation).
pub fn contact_transform(c: &pb::ContactFrame) -> Result<TransformStamped, MapError> {
    let f = finger(c.finger)?;
    Ok(TransformStamped {
        header: header(c.header.as_ref(), &c.frame),
        child_frame_id: contact_frame(f),
        translation: vector(c.point.as_ref(), "point")?,
        rotation: Quaternion::default(),
    })
}

/// `<frame>` → `object`.
pub fn object_transform(o: &pb::ObjectState) -> Result<TransformStamped, MapError> {
    let translation = vector(o.position.as_ref(), "position")?;
    let q = o
        .orientation
        .as_ref()
        .ok_or(MapError::Missing("orientation"))?;
    let parts = [q.w, q.x, q.y, q.z];
    if let Some(index) = parts.iter().position(|x| !x.is_finite()) {
        return Err(MapError::NonFinite {
            what: "orientation",
            index,
            value: parts[index],
        });
    }
    let u = q
        .normalized()
        .ok_or(MapError::Missing("orientation (zero quaternion)"))?;
    Ok(TransformStamped {
        header: header(o.header.as_ref(), &o.frame),
        child_frame_id: OBJECT_FRAME.to_string(),
        translation,
        rotation: Quaternion {
            x: u.x,
            y: u.y,
            z: u.z,
            w: u.w,
        },
    })
}

/// palm → `fingertip_<finger>` for every finger of the telemetry.
pub fn fingertip_transforms(t: &pb::ControllerTelemetry) -> Result<TfMessage, MapError> {
    let transforms = t
        .fingers
        .iter()
        .map(|f| {
            Ok(TransformStamped {
                header: header(t.header.as_ref(), PALM_FRAME),
                child_frame_id: fingertip_frame(finger(f.finger)?),
                translation: vector(f.position.as_ref(), "fingers.position")?,
                rotation: Quaternion::default(),
            })
        })
        .collect::<Result<_, MapError>>()?;
    Ok(TfMessage { transforms })
}
