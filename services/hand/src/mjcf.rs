//! A deliberately small MJCF reader: exactly what the hand's kinematics need, no more.
//!
//! Supported: `<compiler angle>` (radian or degree), body/site/geom `pos` and `quat`
//! (normalised, as MuJoCo does), single hinge `joint` per body with `pos`, `axis`, `range`,
//! `motor` with `joint`, `ctrlrange`, `gear`. Anything that changes the kinematics and is not
//! supported (euler, axisangle, xyaxes, zaxis, fromto, other joint types) is an error, never
//! silently ignored.

use nalgebra::{Isometry3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use roxmltree::{Document, Node};

use crate::chain::{FingerChain, JointAxis};
use crate::error::HandError;
use crate::finger::Finger;
use crate::model::FingertipCapsule;

/// Everything read for one finger.
#[derive(Clone)]
pub(crate) struct ParsedFinger {
    pub chain: FingerChain,
    pub joint_names: [String; 4],
    pub limits: [(f64, f64); 4],
    pub torque_ranges: [(f64, f64); 4],
    pub capsule: FingertipCapsule,
}

const UNSUPPORTED_ORIENTATION: [&str; 4] = ["euler", "axisangle", "xyaxes", "zaxis"];

fn name_of(node: Node) -> String {
    node.attribute("name")
        .unwrap_or(node.tag_name().name())
        .to_string()
}

fn floats<const N: usize>(node: Node, attr: &str) -> Result<Option<[f64; N]>, HandError> {
    let Some(text) = node.attribute(attr) else {
        return Ok(None);
    };
    let bad = |reason: String| HandError::BadAttribute {
        element: name_of(node),
        attr: attr.to_string(),
        reason,
    };
    let mut out = [0.0; N];
    let mut count = 0;
    for token in text.split_whitespace() {
        if count == N {
            return Err(bad(format!("more than {N} numbers")));
        }
        let value: f64 = token
            .parse()
            .map_err(|_| bad(format!("`{token}` is not a number")))?;
        if !value.is_finite() {
            return Err(bad(format!("`{token}` is not finite")));
        }
        out[count] = value;
        count += 1;
    }
    if count != N {
        return Err(bad(format!("expected {N} numbers, found {count}")));
    }
    Ok(Some(out))
}

/// The `pos`/`quat` frame of a body, site or geom relative to its parent.
fn local_frame(node: Node) -> Result<Isometry3<f64>, HandError> {
    for attr in UNSUPPORTED_ORIENTATION {
        if node.attribute(attr).is_some() {
            return Err(HandError::Unsupported {
                element: name_of(node),
                attr: attr.to_string(),
            });
        }
    }
    let pos = floats::<3>(node, "pos")?.unwrap_or([0.0; 3]);
    let quat = match floats::<4>(node, "quat")? {
        None => UnitQuaternion::identity(),
        Some([w, x, y, z]) => {
            let q = Quaternion::new(w, x, y, z);
            if q.norm() < 1e-12 {
                return Err(HandError::BadAttribute {
                    element: name_of(node),
                    attr: "quat".into(),
                    reason: "zero quaternion".into(),
                });
            }
            UnitQuaternion::from_quaternion(q)
        }
    };
    Ok(Isometry3::from_parts(
        Translation3::new(pos[0], pos[1], pos[2]),
        quat,
    ))
}

fn find_named<'a, 'i>(doc: &'a Document<'i>, tag: &str, name: &str) -> Option<Node<'a, 'i>> {
    doc.descendants()
        .find(|n| n.has_tag_name(tag) && n.attribute("name") == Some(name))
}

/// Angle scale from `<compiler angle=...>`: MuJoCo's default is degrees.
fn angle_scale(doc: &Document) -> Result<f64, HandError> {
    let angle = doc
        .descendants()
        .filter(|n| n.has_tag_name("compiler"))
        .find_map(|n| n.attribute("angle"))
        .unwrap_or("degree");
    match angle {
        "radian" => Ok(1.0),
        "degree" => Ok(std::f64::consts::PI / 180.0),
        other => Err(HandError::BadAttribute {
            element: "compiler".into(),
            attr: "angle".into(),
            reason: format!("`{other}` is neither radian nor degree"),
        }),
    }
}

fn hinge_of<'a, 'i>(body: Node<'a, 'i>) -> Result<Option<Node<'a, 'i>>, HandError> {
    let mut joints = body
        .children()
        .filter(|c| c.is_element() && (c.has_tag_name("joint") || c.has_tag_name("freejoint")));
    let Some(joint) = joints.next() else {
        return Ok(None);
    };
    if joints.next().is_some() {
        return Err(HandError::Unsupported {
            element: name_of(body),
            attr: "several joints in one body".into(),
        });
    }
    if joint.has_tag_name("freejoint") || joint.attribute("type").is_some_and(|t| t != "hinge") {
        return Err(HandError::Unsupported {
            element: name_of(joint),
            attr: "type (only hinge)".into(),
        });
    }
    Ok(Some(joint))
}

fn motor_range(doc: &Document, joint: &str, scale_name: &str) -> Result<(f64, f64), HandError> {
    let motor = doc
        .descendants()
        .find(|n| n.has_tag_name("motor") && n.attribute("joint") == Some(joint))
        .ok_or_else(|| HandError::NoMotor(joint.to_string()))?;
    let [lo, hi] = floats::<2>(motor, "ctrlrange")?.ok_or_else(|| HandError::BadAttribute {
        element: name_of(motor),
        attr: "ctrlrange".into(),
        reason: format!("missing (the torque limit of {scale_name})"),
    })?;
    let gear = match motor.attribute("gear") {
        None => 1.0,
        Some(text) => text
            .split_whitespace()
            .next()
            .and_then(|t| t.parse::<f64>().ok())
            .ok_or_else(|| HandError::BadAttribute {
                element: name_of(motor),
                attr: "gear".into(),
                reason: "not a number".into(),
            })?,
    };
    let (a, b) = (lo * gear, hi * gear);
    Ok((a.min(b), a.max(b)))
}

fn parse_finger(
    doc: &Document,
    palm: Node,
    finger: Finger,
    angle: f64,
) -> Result<ParsedFinger, HandError> {
    let prefix = finger.prefix();
    let tip_name = format!("{prefix}_tip");
    let tip_body = doc
        .descendants()
        .find(|n| n.has_tag_name("body") && n.attribute("name") == Some(tip_name.as_str()))
        .ok_or_else(|| HandError::BodyNotFound(tip_name.clone()))?;

    // Bodies from just below the palm down to the tip body.
    let mut path: Vec<Node> = Vec::new();
    let mut cursor = Some(tip_body);
    while let Some(node) = cursor {
        if node == palm {
            break;
        }
        if !node.has_tag_name("body") {
            return Err(HandError::BodyNotFound(format!(
                "palm as an ancestor of {tip_name}"
            )));
        }
        path.push(node);
        cursor = node.parent_element();
    }
    if cursor != Some(palm) {
        return Err(HandError::BodyNotFound(format!(
            "palm as an ancestor of {tip_name}"
        )));
    }
    path.reverse();

    let mut fixed = [Isometry3::identity(); 4];
    let mut joints = [JointAxis {
        origin: Vector3::zeros(),
        axis: Vector3::z_axis(),
    }; 4];
    let mut names: [String; 4] = Default::default();
    let mut limits = [(0.0, 0.0); 4];
    let mut torque_ranges = [(0.0, 0.0); 4];
    let mut pending = Isometry3::identity();
    let mut count = 0usize;
    for body in &path {
        pending *= local_frame(*body)?;
        if let Some(joint) = hinge_of(*body)? {
            if count == 4 {
                return Err(HandError::JointCount {
                    finger: prefix.into(),
                    found: 5,
                });
            }
            let name = joint
                .attribute("name")
                .ok_or_else(|| HandError::BadAttribute {
                    element: name_of(*body),
                    attr: "joint name".into(),
                    reason: "missing".into(),
                })?;
            let origin = floats::<3>(joint, "pos")?.unwrap_or([0.0; 3]);
            let axis = floats::<3>(joint, "axis")?.unwrap_or([0.0, 0.0, 1.0]);
            let axis = Vector3::from(axis);
            if axis.norm() < 1e-12 {
                return Err(HandError::BadAttribute {
                    element: name.into(),
                    attr: "axis".into(),
                    reason: "zero".into(),
                });
            }
            let [lo, hi] = floats::<2>(joint, "range")?.ok_or_else(|| HandError::BadAttribute {
                element: name.into(),
                attr: "range".into(),
                reason: "missing".into(),
            })?;
            if lo >= hi {
                return Err(HandError::BadAttribute {
                    element: name.into(),
                    attr: "range".into(),
                    reason: "lower ≥ upper".into(),
                });
            }
            fixed[count] = pending;
            pending = Isometry3::identity();
            joints[count] = JointAxis {
                origin: Vector3::from(origin),
                axis: Unit::new_normalize(axis),
            };
            limits[count] = (lo * angle, hi * angle);
            torque_ranges[count] = motor_range(doc, name, name)?;
            names[count] = name.to_string();
            count += 1;
        }
    }
    if count != 4 {
        return Err(HandError::JointCount {
            finger: prefix.into(),
            found: count,
        });
    }

    let site = tip_body
        .children()
        .find(|n| n.has_tag_name("site") && n.attribute("name") == Some(tip_name.as_str()))
        .ok_or_else(|| HandError::BodyNotFound(format!("site {tip_name}")))?;
    let site_frame = local_frame(site)?;
    let tip = pending * site_frame;

    let geom = tip_body
        .children()
        .find(|n| n.has_tag_name("geom") && n.attribute("type") == Some("capsule"))
        .ok_or_else(|| HandError::Missing(format!("capsule geom in {tip_name}")))?;
    if geom.attribute("fromto").is_some() {
        return Err(HandError::Unsupported {
            element: name_of(geom),
            attr: "fromto".into(),
        });
    }
    let [radius, half_length] =
        floats::<2>(geom, "size")?.ok_or_else(|| HandError::BadAttribute {
            element: name_of(geom),
            attr: "size".into(),
            reason: "missing".into(),
        })?;
    let geom_in_site = site_frame.inverse() * local_frame(geom)?;
    let capsule = FingertipCapsule {
        center: geom_in_site.translation.vector,
        axis: Unit::new_normalize(geom_in_site.rotation * Vector3::z()),
        radius,
        half_length,
    };

    Ok(ParsedFinger {
        chain: FingerChain { fixed, joints, tip },
        joint_names: names,
        limits,
        torque_ranges,
        capsule,
    })
}

/// Parse the four finger chains of an MJCF document.
pub(crate) fn parse(text: &str) -> Result<[ParsedFinger; 4], HandError> {
    let doc = Document::parse(text)?;
    if !doc.root_element().has_tag_name("mujoco") {
        return Err(HandError::Missing("mujoco".into()));
    }
    let angle = angle_scale(&doc)?;
    let palm =
        find_named(&doc, "body", "palm").ok_or_else(|| HandError::BodyNotFound("palm".into()))?;
    Ok([
        parse_finger(&doc, palm, Finger::Index, angle)?,
        parse_finger(&doc, palm, Finger::Middle, angle)?,
        parse_finger(&doc, palm, Finger::Ring, angle)?,
        parse_finger(&doc, palm, Finger::Thumb, angle)?,
    ])
}
