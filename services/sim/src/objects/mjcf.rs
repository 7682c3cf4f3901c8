//! MJCF text of each object's body (free joint, explicit inertial, collision geometry and
//! internal mass).

use std::fmt::Write;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use super::{InternalJoint, MassProperties, ObjectKind};

pub(crate) fn v3(v: &Vector3<f64>) -> String {
    format!("{:.17e} {:.17e} {:.17e}", v.x, v.y, v.z)
}

pub(crate) fn quat(q: &UnitQuaternion<f64>) -> String {
    format!("{:.17e} {:.17e} {:.17e} {:.17e}", q.w, q.i, q.j, q.k)
}

const SURFACE: &str = r#"condim="4" friction="1 0.01 0.0005" solref="0.01 1""#;
const GHOST: &str = r#"contype="0" conaffinity="0" group="3" mass="0""#;

fn collision_geoms(kind: ObjectKind, out: &mut String) {
    match kind {
        ObjectKind::Cuboid => {
            let _ = writeln!(
                out,
                r#"      <geom name="object" type="box" size="0.025 0.025 0.045" {SURFACE} rgba="0.8 0.5 0.2 1"/>"#
            );
        }
        ObjectKind::Baseball => {
            let _ = writeln!(
                out,
                r#"      <geom name="object" type="sphere" size="0.0366" {SURFACE} rgba="0.95 0.95 0.9 1"/>"#
            );
        }
        ObjectKind::Tumbler => {
            let _ = writeln!(
                out,
                r#"      <geom name="object" type="cylinder" size="0.035 0.05" {SURFACE} rgba="0.3 0.5 0.9 0.6"/>"#
            );
        }
        ObjectKind::Glass => {
            let _ = writeln!(
                out,
                r#"      <geom name="object" type="cylinder" size="0.035 0.055" {SURFACE} rgba="0.8 0.9 1 0.4"/>"#
            );
        }
        ObjectKind::Ring => {
            // 12 box segments approximate the annulus r ∈ [0.030, 0.045], h = 0.02.
            let (a, b) = (0.030f64, 0.045f64);
            let mid = 0.5 * (a + b);
            let half_tangential = mid * (std::f64::consts::PI / 12.0).tan() * 1.02;
            for k in 0..12 {
                let phi = k as f64 * std::f64::consts::PI / 6.0;
                let pos = Vector3::new(mid * phi.cos(), mid * phi.sin(), 0.0);
                let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), phi);
                let _ = writeln!(
                    out,
                    r#"      <geom name="object_seg{k}" type="box" size="{} {half_tangential} 0.01" pos="{}" quat="{}" {SURFACE} rgba="0.6 0.6 0.6 1"/>"#,
                    0.5 * (b - a),
                    v3(&pos),
                    quat(&q)
                );
            }
            let _ = writeln!(
                out,
                r#"      <geom name="object_mass" type="box" size="0.006 0.01 0.01" pos="0.024 0 0" {SURFACE} rgba="0.7 0.2 0.2 1"/>"#
            );
        }
    }
}

/// The `<body name="object">` element at `pose` (world frame), with MuJoCo inertials set to
/// exactly [`ObjectKind::mass_properties`].
pub(crate) fn object_body_xml(
    kind: ObjectKind,
    props: &MassProperties,
    pose: &Isometry3<f64>,
) -> String {
    let mut out = String::new();
    let r = &props.rigid;
    let _ = writeln!(
        out,
        r#"    <body name="object" pos="{}" quat="{}">"#,
        v3(&pose.translation.vector),
        quat(&pose.rotation)
    );
    let _ = writeln!(out, r#"      <freejoint name="object"/>"#);
    let _ = writeln!(
        out,
        r#"      <inertial pos="{}" mass="{:.17e}" diaginertia="{}"/>"#,
        v3(&r.com),
        r.mass,
        v3(&r.inertia)
    );
    collision_geoms(kind, &mut out);
    if let Some(m) = &props.internal {
        match m.joint {
            InternalJoint::Slides {
                lower,
                upper,
                frictionloss,
                damping,
            } => {
                let _ = writeln!(
                    out,
                    r#"      <body name="object_internal" pos="{}">"#,
                    v3(&m.rest)
                );
                for (axis, name, i) in [("1 0 0", "x", 0), ("0 1 0", "y", 1), ("0 0 1", "z", 2)] {
                    let _ = writeln!(
                        out,
                        r#"        <joint name="internal_{name}" type="slide" axis="{axis}" range="{:.17e} {:.17e}" frictionloss="{frictionloss:.17e}" damping="{damping:.17e}"/>"#,
                        lower[i], upper[i]
                    );
                }
                let _ = writeln!(
                    out,
                    r#"        <inertial pos="0 0 0" mass="{:.17e}" diaginertia="{}"/>"#,
                    m.mass,
                    v3(&m.inertia)
                );
                let _ = writeln!(
                    out,
                    r#"        <geom type="sphere" size="0.012" {GHOST} rgba="0.9 0.9 0.6 1"/>"#
                );
                let _ = writeln!(out, "      </body>");
            }
            InternalJoint::Pendulum {
                pivot,
                length,
                damping,
            } => {
                let _ = writeln!(
                    out,
                    r#"      <body name="object_internal" pos="{}">"#,
                    v3(&pivot)
                );
                for (axis, name) in [("1 0 0", "x"), ("0 1 0", "y")] {
                    let _ = writeln!(
                        out,
                        r#"        <joint name="internal_{name}" type="hinge" axis="{axis}" damping="{damping:.17e}"/>"#
                    );
                }
                let bob = Vector3::new(0.0, 0.0, -length);
                let _ = writeln!(
                    out,
                    r#"        <inertial pos="{}" mass="{:.17e}" diaginertia="{}"/>"#,
                    v3(&bob),
                    m.mass,
                    v3(&m.inertia)
                );
                let _ = writeln!(
                    out,
                    r#"        <geom type="sphere" size="0.005" pos="{}" {GHOST} rgba="0.2 0.4 1 1"/>"#,
                    v3(&bob)
                );
                let _ = writeln!(out, "      </body>");
            }
        }
    }
    let _ = writeln!(out, "    </body>");
    out
}
