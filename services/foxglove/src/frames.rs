//! `/tf`: the frames the 3-D panel places things in, from handsync's messages.
//!
//! The palm is the root ([`PALM_FRAME`]); every vector handsync publishes is in the palm frame
//! unless its message names another. Two kinds of transforms:
//! - palm → `fingertip_<finger>` from [`pb::ControllerTelemetry`]: `fingers[i].position` is
//!   the fingertip x_i in the palm frame; the rotation is the identity (handsync carries no
//!   fingertip orientation);
//! - `<frame>` → [`OBJECT_FRAME`] from [`pb::ObjectState`]: its position and orientation in the
//!   frame it names (the palm, from the sim).

use crate::{
    MapError, MapResult, OBJECT_FRAME, PALM_FRAME, finger_of, fingertip_frame, frame_or_palm,
    stamp, vec3,
};
use foxglove::messages::{FrameTransform, FrameTransforms, Quaternion, Vector3};
use handsync_proto::v1 as pb;

/// A Foxglove vector from three components.
pub(crate) fn vector3(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

/// The palm → fingertip transform of every finger the telemetry carries. Refuses the whole
/// message when one finger is unknown or its position is missing or not finite: a half-updated
/// hand in the 3-D panel would mislead.
pub fn fingertip_transforms(m: &pb::ControllerTelemetry) -> MapResult<FrameTransforms> {
    let timestamp = stamp(m.header.as_ref());
    let transforms = m
        .fingers
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let finger = finger_of(f.finger, || format!("fingers[{i}].finger"))?;
            let p = vec3(f.position.as_ref(), || format!("fingers[{i}].position"))?;
            Ok(FrameTransform {
                timestamp,
                parent_frame_id: PALM_FRAME.to_string(),
                child_frame_id: fingertip_frame(finger),
                translation: Some(vector3(p)),
                rotation: Some(Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w: 1.0,
                }),
            })
        })
        .collect::<MapResult<Vec<_>>>()?;
    Ok(FrameTransforms { transforms })
}

/// The object's orientation as a unit Foxglove quaternion: a missing one is the identity, a
/// non-finite or zero one is refused, any other is normalised.
fn unit_rotation(q: Option<&pb::Quat>) -> MapResult<Quaternion> {
    let q = q.copied().unwrap_or(pb::Quat::IDENTITY);
    let c = [q.w, q.x, q.y, q.z];
    if !c.iter().all(|v| v.is_finite()) {
        return Err(MapError::NonFinite {
            what: "orientation".into(),
        });
    }
    let u = q.normalized().ok_or_else(|| MapError::Degenerate {
        what: "orientation".into(),
    })?;
    Ok(Quaternion {
        x: u.x,
        y: u.y,
        z: u.z,
        w: u.w,
    })
}

/// The `<frame>` → object transform (frame: the one the message names, the palm if empty).
pub fn object_transform(m: &pb::ObjectState) -> MapResult<FrameTransform> {
    let p = vec3(m.position.as_ref(), || "position".into())?;
    Ok(FrameTransform {
        timestamp: stamp(m.header.as_ref()),
        parent_frame_id: frame_or_palm(&m.frame),
        child_frame_id: OBJECT_FRAME.to_string(),
        translation: Some(vector3(p)),
        rotation: Some(unit_rotation(m.orientation.as_ref())?),
    })
}
