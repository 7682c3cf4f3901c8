//! `/scene`: what the 3-D panel draws, as [`SceneUpdate`]s of named entities (an update
//! replaces the entity of the same id, so each source updates only its own):
//!
//! | entity id | frame | from | drawn as |
//! |---|---|---|---|
//! | `fingertips` | palm | [`pb::ControllerTelemetry`] | a sphere per fingertip x_i (green coupled, orange not) |
//! | `contact/<finger>` | the contact's | [`pb::ContactFrame`] on `contact/<finger>` | an arrow along n̂ from the contact point (blue) |
//! | `contact_gt/<finger>` | the contact's | [`pb::ContactFrame`] on `debug/contact/<finger>` | the same, red: the sim's ground truth |
//! | `object` | object | [`pb::ObjectState`] | the object's primitive ([`object_shape`]) |
//! | `plan` | palm | [`pb::GraspPlan`] | the attractors x⁽²⁾ (yellow) and x⁽¹⁾ (grey) of every finger |
//!
//! A contact that is not in contact deletes its arrow. Every entity is frame-locked: it
//! follows its frame's newest transform on `/tf`.

use crate::frames::vector3;
use crate::{MapError, MapResult, OBJECT_FRAME, PALM_FRAME, finger_of, frame_or_palm, stamp, vec3};
use foxglove::messages::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, Pose, Quaternion, SceneEntity,
    SceneEntityDeletion, SceneUpdate, SpherePrimitive, scene_entity_deletion,
};
use handsync_bus::finger_chunk;
use handsync_proto::v1 as pb;

/// Diameter of a fingertip sphere, metres (about the BioTac's).
pub const FINGERTIP_DIAMETER: f64 = 0.024;
/// Shaft length of a contact arrow with no force, metres; [`ARROW_PER_NEWTON`] adds to it.
pub const ARROW_BASE_LENGTH: f64 = 0.02;
/// Shaft length added per newton of normal force, metres.
pub const ARROW_PER_NEWTON: f64 = 0.004;
/// Longest contact arrow shaft, metres.
pub const ARROW_MAX_LENGTH: f64 = 0.06;
/// Diameter of a plan attractor sphere, metres.
pub const ATTRACTOR_DIAMETER: f64 = 0.012;

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}
const COUPLED: Color = rgba(0.2, 0.8, 0.3, 0.9);
const UNCOUPLED: Color = rgba(1.0, 0.55, 0.1, 0.9);
const ESTIMATED: Color = rgba(0.2, 0.5, 1.0, 1.0);
const GROUND_TRUTH: Color = rgba(0.9, 0.15, 0.15, 1.0);
const OBJECT: Color = rgba(0.6, 0.6, 0.7, 0.5);
const ATTRACTOR: Color = rgba(1.0, 0.85, 0.1, 0.9);
const START: Color = rgba(0.5, 0.5, 0.5, 0.7);

const IDENTITY: Quaternion = Quaternion {
    x: 0.0,
    y: 0.0,
    z: 0.0,
    w: 1.0,
};

fn pose_at(p: [f64; 3], orientation: Quaternion) -> Option<Pose> {
    Some(Pose {
        position: Some(vector3(p)),
        orientation: Some(orientation),
    })
}

fn sphere(p: [f64; 3], diameter: f64, color: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: pose_at(p, IDENTITY),
        size: Some(vector3([diameter; 3])),
        color: Some(color),
    }
}

fn entity(id: String, frame: String, header: Option<&pb::Header>) -> SceneEntity {
    SceneEntity {
        timestamp: stamp(header),
        frame_id: frame,
        id,
        frame_locked: true,
        ..Default::default()
    }
}

/// The scene entity id of one finger's contact arrow: `contact/<finger>`, or
/// `contact_gt/<finger>` for the sim's ground truth.
pub fn contact_entity_id(finger: pb::Finger, ground_truth: bool) -> String {
    let kind = if ground_truth {
        "contact_gt"
    } else {
        "contact"
    };
    format!("{kind}/{}", finger_chunk(finger))
}

/// A sphere at every fingertip the telemetry carries (palm frame), green when the finger is
/// coupled, orange when not. Refuses the message when a finger is unknown or a position is
/// missing or not finite.
pub fn fingertips(m: &pb::ControllerTelemetry) -> MapResult<SceneUpdate> {
    let mut e = entity("fingertips".into(), PALM_FRAME.into(), m.header.as_ref());
    for (i, f) in m.fingers.iter().enumerate() {
        finger_of(f.finger, || format!("fingers[{i}].finger"))?;
        let p = vec3(f.position.as_ref(), || format!("fingers[{i}].position"))?;
        let color = if f.coupled { COUPLED } else { UNCOUPLED };
        e.spheres.push(sphere(p, FINGERTIP_DIAMETER, color));
    }
    Ok(SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    })
}

/// The rotation taking +x (a Foxglove arrow's direction) onto the unit vector `n`.
pub fn rotation_from_x(n: [f64; 3]) -> Quaternion {
    // q = (1 + x·n, x × n), normalised; x × n = (0, −n_z, n_y).
    let w = 1.0 + n[0];
    if w < 1e-9 {
        // n = −x: half a turn about z.
        return Quaternion {
            x: 0.0,
            y: 0.0,
            z: 1.0,
            w: 0.0,
        };
    }
    let (y, z) = (-n[2], n[1]);
    let norm = (w * w + y * y + z * z).sqrt();
    Quaternion {
        x: 0.0,
        y: y / norm,
        z: z / norm,
        w: w / norm,
    }
}

/// The arrow of one contact: from the contact point along n̂ (toward the object), its shaft
/// [`ARROW_BASE_LENGTH`] plus [`ARROW_PER_NEWTON`] per newton of normal force, at most
/// [`ARROW_MAX_LENGTH`]; blue when estimated, red for the sim's ground truth
/// (`ground_truth`). A contact not in contact deletes the finger's arrow. Refuses an unknown
/// finger, a missing or non-finite point or normal, a zero normal, a non-finite force.
pub fn contact(m: &pb::ContactFrame, ground_truth: bool) -> MapResult<SceneUpdate> {
    let finger = finger_of(m.finger, || "finger".into())?;
    let id = contact_entity_id(finger, ground_truth);
    if m.status != pb::ContactStatus::InContact as i32 {
        return Ok(SceneUpdate {
            deletions: vec![SceneEntityDeletion {
                timestamp: stamp(m.header.as_ref()),
                r#type: scene_entity_deletion::Type::MatchingId as i32,
                id,
            }],
            entities: Vec::new(),
        });
    }
    let point = vec3(m.point.as_ref(), || "point".into())?;
    let n = vec3(m.normal.as_ref(), || "normal".into())?;
    if !m.force.is_finite() {
        return Err(MapError::NonFinite {
            what: "force".into(),
        });
    }
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len < 1e-9 {
        return Err(MapError::Degenerate {
            what: "normal".into(),
        });
    }
    let unit = [n[0] / len, n[1] / len, n[2] / len];
    let shaft = (ARROW_BASE_LENGTH + ARROW_PER_NEWTON * m.force.max(0.0)).min(ARROW_MAX_LENGTH);
    let mut e = entity(id, frame_or_palm(&m.frame), m.header.as_ref());
    e.arrows.push(ArrowPrimitive {
        pose: pose_at(point, rotation_from_x(unit)),
        shaft_length: shaft,
        shaft_diameter: 0.003,
        head_length: 0.008,
        head_diameter: 0.007,
        color: Some(if ground_truth {
            GROUND_TRUTH
        } else {
            ESTIMATED
        }),
    });
    Ok(SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    })
}

/// The primitive drawn for an object, centred on the object frame's origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectShape {
    /// A box of these side lengths (x, y, z), metres.
    Box([f64; 3]),
    /// A sphere of this diameter, metres.
    Sphere(f64),
    /// A cylinder along z of this diameter and height, metres.
    Cylinder {
        /// Diameter, metres.
        diameter: f64,
        /// Height along z, metres.
        height: f64,
    },
}

/// The side of the cube drawn for an object whose name is not one of the sim's.
pub const UNKNOWN_OBJECT_SIDE: f64 = 0.05;

/// The shape drawn for the object `name` ([`pb::ObjectState::name`]). No message carries an
/// object's size, so these are the sim's objects as `services/sim/src/objects/mod.rs`
/// documents them (object frame: origin at the geometric centre, z along the axis); the ring
/// is drawn as its outer cylinder. Any other name is a cube of [`UNKNOWN_OBJECT_SIDE`].
pub fn object_shape(name: &str) -> ObjectShape {
    match name {
        "cuboid" => ObjectShape::Box([0.05, 0.05, 0.09]),
        "baseball" => ObjectShape::Sphere(2.0 * 0.0366),
        "tumbler" => ObjectShape::Cylinder {
            diameter: 0.07,
            height: 0.10,
        },
        "ring" => ObjectShape::Cylinder {
            diameter: 0.09,
            height: 0.02,
        },
        "glass" => ObjectShape::Cylinder {
            diameter: 0.07,
            height: 0.11,
        },
        _ => ObjectShape::Box([UNKNOWN_OBJECT_SIDE; 3]),
    }
}

/// The object as its primitive in the object frame (placed by `/tf`'s object transform).
/// Refuses what [`crate::frames::object_transform`] refuses, so the scene never shows an
/// object the frames do not place.
pub fn object(m: &pb::ObjectState) -> MapResult<SceneUpdate> {
    crate::frames::object_transform(m)?;
    let mut e = entity("object".into(), OBJECT_FRAME.into(), m.header.as_ref());
    let at = pose_at([0.0; 3], IDENTITY);
    match object_shape(&m.name) {
        ObjectShape::Box(size) => e.cubes.push(CubePrimitive {
            pose: at,
            size: Some(vector3(size)),
            color: Some(OBJECT),
        }),
        ObjectShape::Sphere(d) => e.spheres.push(sphere([0.0; 3], d, OBJECT)),
        ObjectShape::Cylinder { diameter, height } => e.cylinders.push(CylinderPrimitive {
            pose: at,
            size: Some(vector3([diameter, diameter, height])),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(OBJECT),
        }),
    }
    Ok(SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    })
}

/// The plan's attractors in the palm frame (the frame of the contacts it was solved from): a
/// yellow sphere at x⁽²⁾ and a grey one at x⁽¹⁾ per finger. Refuses an unknown finger or a
/// missing or non-finite x⁽¹⁾ or x⁽²⁾.
pub fn plan(m: &pb::GraspPlan) -> MapResult<SceneUpdate> {
    let mut e = entity("plan".into(), PALM_FRAME.into(), m.header.as_ref());
    for (i, f) in m.fingers.iter().enumerate() {
        finger_of(f.finger, || format!("fingers[{i}].finger"))?;
        let x1 = vec3(f.x1.as_ref(), || format!("fingers[{i}].x1"))?;
        let x2 = vec3(f.x2.as_ref(), || format!("fingers[{i}].x2"))?;
        e.spheres.push(sphere(x2, ATTRACTOR_DIAMETER, ATTRACTOR));
        e.spheres.push(sphere(x1, 0.6 * ATTRACTOR_DIAMETER, START));
    }
    Ok(SceneUpdate {
        deletions: Vec::new(),
        entities: vec![e],
    })
}
