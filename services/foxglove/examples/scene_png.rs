//! What a Foxglove client receives on `/scene` and `/tf`, drawn: a WebSocket client speaking
//! Foxglove's protocol (subprotocol `foxglove.sdk.v1`, as `tests/live.rs`) subscribes to a
//! running `handsync-foxglove`'s `/tf` (`foxglove.FrameTransforms`) and `/scene`
//! (`foxglove.SceneUpdate`), decodes every message for a while, keeps the newest transform of
//! each frame and the newest state of each scene entity (updates replace, deletions remove),
//! and renders that last state in the palm frame as a PNG: a perspective view and three
//! orthographic ones. It is the decoded data, not a screenshot of Foxglove.
//!
//!     cargo run -p handsync-foxglove --example scene_png -- \
//!         [--ws ws://127.0.0.1:8765] [--seconds 5] [--out docs/foxglove-scene.png]
//!
//! Drawn: the palm frame's axes (x red, y green, z blue), each fingertip sphere at its
//! diameter (the scene's colours: green coupled, orange not), each contact arrow (blue
//! estimated, red the sim's ground truth) from the contact point along n̂ with its shaft and
//! head lengths, the object's primitive (box, cylinder or sphere) placed by the `object`
//! transform, and the plan's attractors (yellow x⁽²⁾, grey x⁽¹⁾).

use futures::{SinkExt, StreamExt};
use plotters::prelude::*;
use prost::Message as _;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::protocol::Message as Ws;

use foxglove::messages::{
    Color as FoxColor, FrameTransforms, Pose, Quaternion, SceneEntity, SceneUpdate,
};

type V3 = [f64; 3];

#[derive(Debug, Clone, Copy)]
struct Transform {
    t: V3,
    q: [f64; 4], // x, y, z, w
}

impl Transform {
    const IDENTITY: Transform = Transform {
        t: [0.0; 3],
        q: [0.0, 0.0, 0.0, 1.0],
    };
    fn rotation(&self) -> nalgebra::UnitQuaternion<f64> {
        let [x, y, z, w] = self.q;
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
    }
    fn rotate(&self, v: V3) -> V3 {
        (self.rotation() * nalgebra::Vector3::from(v)).into()
    }
    fn apply(&self, v: V3) -> V3 {
        let r = self.rotate(v);
        [r[0] + self.t[0], r[1] + self.t[1], r[2] + self.t[2]]
    }
    /// self ∘ other (other first).
    fn then(&self, other: &Transform) -> Transform {
        let q = (self.rotation() * other.rotation()).into_inner().coords;
        Transform {
            t: self.apply(other.t),
            q: [q.x, q.y, q.z, q.w],
        }
    }
}

fn v3(v: Option<foxglove::messages::Vector3>) -> V3 {
    v.map(|v| [v.x, v.y, v.z]).unwrap_or([0.0; 3])
}

fn quat(q: Option<Quaternion>) -> [f64; 4] {
    q.map(|q| [q.x, q.y, q.z, q.w])
        .unwrap_or([0.0, 0.0, 0.0, 1.0])
}

fn pose(p: Option<Pose>) -> Transform {
    let p = p.unwrap_or_default();
    Transform {
        t: v3(p.position),
        q: quat(p.orientation),
    }
}

fn rgb(c: Option<FoxColor>) -> RGBColor {
    let c = c.unwrap_or(FoxColor {
        r: 0.5,
        g: 0.5,
        b: 0.5,
        a: 1.0,
    });
    let b = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    RGBColor(b(c.r), b(c.g), b(c.b))
}

/// One thing to draw, in the palm frame.
enum Shape {
    Ball {
        at: V3,
        radius: f64,
        color: RGBColor,
    },
    Segment {
        a: V3,
        b: V3,
        color: RGBColor,
        width: u32,
    },
    Label {
        at: V3,
        text: String,
    },
}

/// What the client decoded, by the newest message.
#[derive(Default)]
struct Seen {
    tf: BTreeMap<String, (String, Transform)>,
    entities: BTreeMap<String, SceneEntity>,
    tf_messages: usize,
    scene_messages: usize,
}

impl Seen {
    /// The transform taking `frame` coordinates to the palm frame (identity for `palm`; an
    /// unknown frame is None).
    fn to_palm(&self, frame: &str) -> Option<Transform> {
        let mut t = Transform::IDENTITY;
        let mut f = frame.to_string();
        for _ in 0..8 {
            if f == "palm" {
                return Some(t);
            }
            let (parent, p) = self.tf.get(&f)?;
            t = p.then(&t);
            f = parent.clone();
        }
        None
    }

    fn shapes(&self) -> Vec<Shape> {
        let mut out = Vec::new();
        let axis = |out: &mut Vec<Shape>, t: &Transform, len: f64, width: u32| {
            for (k, color) in [RED, GREEN, BLUE].into_iter().enumerate() {
                let mut e = [0.0; 3];
                e[k] = len;
                out.push(Shape::Segment {
                    a: t.t,
                    b: t.apply(e),
                    color,
                    width,
                });
            }
        };
        axis(&mut out, &Transform::IDENTITY, 0.03, 3);
        out.push(Shape::Label {
            at: [0.0, 0.0, -0.006],
            text: "palm".into(),
        });
        // The object first (behind the rest).
        for e in self.entities.values() {
            let Some(frame) = self.to_palm(&e.frame_id) else {
                continue;
            };
            for c in &e.cubes {
                let t = frame.then(&pose(c.pose));
                let h = v3(c.size).map(|s| s / 2.0);
                let corner = |i: usize| {
                    t.apply([
                        if i & 1 == 0 { -h[0] } else { h[0] },
                        if i & 2 == 0 { -h[1] } else { h[1] },
                        if i & 4 == 0 { -h[2] } else { h[2] },
                    ])
                };
                for i in 0..8 {
                    for bit in [1, 2, 4] {
                        if i & bit == 0 {
                            out.push(Shape::Segment {
                                a: corner(i),
                                b: corner(i | bit),
                                color: RGBColor(90, 90, 120),
                                width: 2,
                            });
                        }
                    }
                }
            }
            for c in &e.cylinders {
                let t = frame.then(&pose(c.pose));
                let s = v3(c.size);
                let ring = |z: f64| -> Vec<V3> {
                    (0..=36)
                        .map(|k| {
                            let a = k as f64 / 36.0 * std::f64::consts::TAU;
                            t.apply([s[0] / 2.0 * a.cos(), s[1] / 2.0 * a.sin(), z])
                        })
                        .collect()
                };
                for z in [-s[2] / 2.0, s[2] / 2.0] {
                    let r = ring(z);
                    for w in r.windows(2) {
                        out.push(Shape::Segment {
                            a: w[0],
                            b: w[1],
                            color: RGBColor(90, 90, 120),
                            width: 2,
                        });
                    }
                }
                for k in 0..4 {
                    let a = k as f64 * std::f64::consts::FRAC_PI_2;
                    let (x, y) = (s[0] / 2.0 * a.cos(), s[1] / 2.0 * a.sin());
                    out.push(Shape::Segment {
                        a: t.apply([x, y, -s[2] / 2.0]),
                        b: t.apply([x, y, s[2] / 2.0]),
                        color: RGBColor(90, 90, 120),
                        width: 2,
                    });
                }
            }
            if e.id == "object" {
                for s in &e.spheres {
                    let t = frame.then(&pose(s.pose));
                    out.push(Shape::Ball {
                        at: t.t,
                        radius: v3(s.size)[0] / 2.0,
                        color: RGBColor(160, 160, 180),
                    });
                }
                axis(&mut out, &frame, 0.02, 2);
                out.push(Shape::Label {
                    at: frame.t,
                    text: "object".into(),
                });
            }
        }
        for e in self.entities.values() {
            let Some(frame) = self.to_palm(&e.frame_id) else {
                continue;
            };
            if e.id != "object" {
                for s in &e.spheres {
                    let t = frame.then(&pose(s.pose));
                    out.push(Shape::Ball {
                        at: t.t,
                        radius: v3(s.size)[0] / 2.0,
                        color: rgb(s.color),
                    });
                }
            }
            for a in &e.arrows {
                let t = frame.then(&pose(a.pose));
                let tip = t.apply([a.shaft_length + a.head_length, 0.0, 0.0]);
                let neck = t.apply([a.shaft_length, 0.0, 0.0]);
                let color = rgb(a.color);
                out.push(Shape::Segment {
                    a: t.t,
                    b: neck,
                    color,
                    width: 3,
                });
                // The head as a cone's outline: four lines from the tip to its base circle.
                for (dy, dz) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                    let r = a.head_diameter / 2.0;
                    out.push(Shape::Segment {
                        a: tip,
                        b: t.apply([a.shaft_length, dy * r, dz * r]),
                        color,
                        width: 2,
                    });
                }
            }
        }
        for (child, (parent, _)) in &self.tf {
            if parent == "palm"
                && child.starts_with("fingertip_")
                && let Some(t) = self.to_palm(child)
            {
                out.push(Shape::Label {
                    at: [t.t[0], t.t[1], t.t[2] + 0.014],
                    text: child.trim_start_matches("fingertip_").into(),
                });
            }
        }
        out
    }
}

/// One view: a name and a projection of palm coordinates onto (right, up) on the picture
/// (metres), plus a depth (toward the viewer) to draw far things first.
struct View {
    name: &'static str,
    axes: (&'static str, &'static str),
    project: fn(V3) -> (f64, f64, f64),
}

const AZIMUTH: f64 = -0.9;
const ELEVATION: f64 = 0.45;

fn perspective(p: V3) -> (f64, f64, f64) {
    let (sa, ca) = AZIMUTH.sin_cos();
    let (se, ce) = ELEVATION.sin_cos();
    let right = -sa * p[0] + ca * p[1];
    let up = -ca * se * p[0] - sa * se * p[1] + ce * p[2];
    let depth = ca * ce * p[0] + sa * ce * p[1] + se * p[2];
    (right, up, depth)
}

const VIEWS: [View; 4] = [
    View {
        name: "3-D (x red, y green, z blue)",
        axes: ("", ""),
        project: perspective,
    },
    View {
        name: "top: (x, y) seen from +z",
        axes: ("x (mm)", "y (mm)"),
        project: |p| (p[0], p[1], p[2]),
    },
    View {
        name: "front: (x, z) seen from -y",
        axes: ("x (mm)", "z (mm)"),
        project: |p| (p[0], p[2], -p[1]),
    },
    View {
        name: "side: (y, z) seen from +x",
        axes: ("y (mm)", "z (mm)"),
        project: |p| (p[1], p[2], p[0]),
    },
];

fn draw(seen: &Seen, out: &str, note: &[String]) -> Result<(), Box<dyn std::error::Error>> {
    let shapes = seen.shapes();
    let root = BitMapBackend::new(out, (1600, 1320)).into_drawing_area();
    root.fill(&WHITE)?;
    let (head, body) = root.split_vertically(176);
    head.draw(&Text::new(
        "handsync-foxglove /scene and /tf as a WebSocket client decoded them (not a Foxglove screenshot)",
        (20, 12),
        ("sans-serif", 30).into_font(),
    ))?;
    for (k, line) in note.iter().enumerate() {
        head.draw(&Text::new(
            line.clone(),
            (20, 52 + 26 * k as i32),
            ("sans-serif", 18).into_font(),
        ))?;
    }
    head.draw(&Text::new(
        "Palm frame, mm. Spheres: fingertips, 24 mm (green coupled, orange not); plan attractors x2 yellow, x1 grey. Arrows: contact normals from the contact point toward the object",
        (20, 52 + 26 * note.len() as i32),
        ("sans-serif", 17).into_font(),
    ))?;
    head.draw(&Text::new(
        "(blue: tactile estimate, red: the sim's ground truth), shaft 2 cm + 4 mm per newton. Box: the object, placed by /tf palm -> object.",
        (20, 74 + 26 * note.len() as i32),
        ("sans-serif", 17).into_font(),
    ))?;
    let panels = body.split_evenly((2, 2));
    for (view, area) in VIEWS.iter().zip(panels.iter()) {
        let pts: Vec<(f64, f64)> = shapes
            .iter()
            .flat_map(|s| match s {
                Shape::Ball { at, radius, .. } => {
                    let (x, y, _) = (view.project)(*at);
                    vec![(x - radius, y - radius), (x + radius, y + radius)]
                }
                Shape::Segment { a, b, .. } => {
                    let (ax, ay, _) = (view.project)(*a);
                    let (bx, by, _) = (view.project)(*b);
                    vec![(ax, ay), (bx, by)]
                }
                Shape::Label { at, .. } => {
                    let (x, y, _) = (view.project)(*at);
                    vec![(x, y)]
                }
            })
            .collect();
        let (mut x0, mut x1, mut y0, mut y1) = pts.iter().fold(
            (f64::MAX, f64::MIN, f64::MAX, f64::MIN),
            |(a, b, c, d), &(x, y)| (a.min(x), b.max(x), c.min(y), d.max(y)),
        );
        // Equal scales on both axes: widen the narrower range around its middle.
        let (w, h) = area.dim_in_pixel();
        let (pw, ph) = (w as f64 - 90.0, h as f64 - 110.0);
        let pad = 0.012;
        (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
        let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let (hx, hy) = (scale * pw / 2.0, scale * ph / 2.0);
        let mm = |v: f64| v * 1000.0;
        let mut chart = ChartBuilder::on(area)
            .caption(view.name, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(if view.axes.0.is_empty() { 0 } else { 40 })
            .y_label_area_size(if view.axes.1.is_empty() { 0 } else { 50 })
            .build_cartesian_2d(mm(cx - hx)..mm(cx + hx), mm(cy - hy)..mm(cy + hy))?;
        if view.axes.0.is_empty() {
            chart
                .configure_mesh()
                .disable_mesh()
                .disable_axes()
                .draw()?;
        } else {
            chart
                .configure_mesh()
                .x_desc(view.axes.0)
                .y_desc(view.axes.1)
                .light_line_style(WHITE.mix(0.0))
                .bold_line_style(BLACK.mix(0.08))
                .draw()?;
        }
        let px_per_m = pw / (2.0 * hx);
        // Far first.
        let mut order: Vec<(f64, &Shape)> = shapes
            .iter()
            .map(|s| {
                let d = match s {
                    Shape::Ball { at, .. } | Shape::Label { at, .. } => (view.project)(*at).2,
                    Shape::Segment { a, b, .. } => {
                        ((view.project)(*a).2 + (view.project)(*b).2) / 2.0
                    }
                };
                (d, s)
            })
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (_, s) in order {
            match s {
                Shape::Ball { at, radius, color } => {
                    let (x, y, _) = (view.project)(*at);
                    let r = (radius * px_per_m).round().max(2.0) as i32;
                    chart.draw_series(std::iter::once(Circle::new(
                        (mm(x), mm(y)),
                        r,
                        color.mix(0.45).filled(),
                    )))?;
                    chart.draw_series(std::iter::once(Circle::new(
                        (mm(x), mm(y)),
                        r,
                        BLACK.mix(0.5).stroke_width(1),
                    )))?;
                }
                Shape::Segment { a, b, color, width } => {
                    let (ax, ay, _) = (view.project)(*a);
                    let (bx, by, _) = (view.project)(*b);
                    chart.draw_series(std::iter::once(PathElement::new(
                        vec![(mm(ax), mm(ay)), (mm(bx), mm(by))],
                        color.stroke_width(*width),
                    )))?;
                }
                Shape::Label { at, text } => {
                    let (x, y, _) = (view.project)(*at);
                    chart.draw_series(std::iter::once(Text::new(
                        text.clone(),
                        (mm(x), mm(y)),
                        ("sans-serif", 16).into_font().color(&BLACK.mix(0.8)),
                    )))?;
                }
            }
        }
    }
    root.present()?;
    Ok(())
}

#[tokio::main(flavor = "current_thread")]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut ws_url = "ws://127.0.0.1:8765".to_string();
    let mut seconds = 5.0f64;
    let mut out = "docs/foxglove-scene.png".to_string();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--ws" => ws_url = value()?,
            "--seconds" => seconds = value()?.parse()?,
            "--out" => out = value()?,
            _ => return Err(format!("unknown argument {a}; see the example's doc").into()),
        }
    }
    let mut req = ws_url.as_str().into_client_request()?;
    req.headers_mut().insert(
        "sec-websocket-protocol",
        HeaderValue::from_static("foxglove.sdk.v1"),
    );
    let (mut ws, _) = tokio::time::timeout(
        Duration::from_secs(10),
        tokio_tungstenite::connect_async(req),
    )
    .await??;

    // serverInfo, advertisements; subscribe /tf (id 1) and /scene (id 2) once both are seen.
    let mut ids: BTreeMap<String, u64> = BTreeMap::new();
    let mut server = String::new();
    let deadline = Instant::now() + Duration::from_secs(10);
    while !(ids.contains_key("/tf") && ids.contains_key("/scene")) {
        let left = deadline.saturating_duration_since(Instant::now());
        let Ok(Some(msg)) = tokio::time::timeout(left, ws.next()).await else {
            return Err(format!("no /tf and /scene advertised by {ws_url} within 10 s").into());
        };
        if let Ws::Text(text) = msg? {
            let v: serde_json::Value = serde_json::from_str(&text)?;
            match v["op"].as_str() {
                Some("serverInfo") => server = v["name"].as_str().unwrap_or("").to_string(),
                Some("advertise") => {
                    for c in v["channels"].as_array().into_iter().flatten() {
                        if let (Some(t), Some(id)) = (c["topic"].as_str(), c["id"].as_u64()) {
                            ids.insert(t.to_string(), id);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    let subscribe = serde_json::json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": ids["/tf"]},
        {"id": 2, "channelId": ids["/scene"]},
    ]});
    ws.send(Ws::Text(subscribe.to_string().into())).await?;

    let mut seen = Seen::default();
    let mut bad = 0usize;
    let mut last_log_ns = 0u64;
    let end = Instant::now() + Duration::from_secs_f64(seconds);
    while let Ok(Some(msg)) =
        tokio::time::timeout(end.saturating_duration_since(Instant::now()), ws.next()).await
    {
        let Ws::Binary(b) = msg? else { continue };
        if b.len() < 13 || b[0] != 0x01 {
            continue;
        }
        let sub = u32::from_le_bytes([b[1], b[2], b[3], b[4]]);
        last_log_ns = u64::from_le_bytes(b[5..13].try_into()?);
        let payload = &b[13..];
        match sub {
            1 => match FrameTransforms::decode(payload) {
                Ok(tf) => {
                    seen.tf_messages += 1;
                    for t in tf.transforms {
                        seen.tf.insert(
                            t.child_frame_id.clone(),
                            (
                                t.parent_frame_id.clone(),
                                Transform {
                                    t: v3(t.translation),
                                    q: quat(t.rotation),
                                },
                            ),
                        );
                    }
                }
                Err(_) => bad += 1,
            },
            2 => match SceneUpdate::decode(payload) {
                Ok(up) => {
                    seen.scene_messages += 1;
                    for d in up.deletions {
                        seen.entities.remove(&d.id);
                    }
                    for e in up.entities {
                        seen.entities.insert(e.id.clone(), e);
                    }
                }
                Err(_) => bad += 1,
            },
            _ => {}
        }
    }
    let _ = ws.close(None).await;
    if seen.tf_messages == 0 || seen.scene_messages == 0 {
        return Err(format!(
            "in {seconds} s: {} /tf and {} /scene messages: is the bus carrying data?",
            seen.tf_messages, seen.scene_messages
        )
        .into());
    }

    let entities: Vec<String> = seen
        .entities
        .iter()
        .map(|(id, e)| {
            let n = e.spheres.len() + e.arrows.len() + e.cubes.len() + e.cylinders.len();
            format!("{id} ({n})")
        })
        .collect();
    let secs = last_log_ns / 1_000_000_000;
    let note = vec![
        format!(
            "server \"{server}\" at {ws_url}: {} /tf and {} /scene messages decoded in {seconds} s ({bad} undecodable); the newest state, log time {:02}:{:02}:{:02}.{:03} UTC:",
            seen.tf_messages,
            seen.scene_messages,
            secs / 3600 % 24,
            secs / 60 % 60,
            secs % 60,
            last_log_ns / 1_000_000 % 1000
        ),
        format!(
            "/scene entities (primitives): {}",
            entities.join(", ").replace(" (1)", "")
        ),
        format!(
            "/tf frames under palm: {}",
            seen.tf.keys().cloned().collect::<Vec<_>>().join(", ")
        ),
    ];
    println!("{}", note.join("\n"));
    for (child, (parent, t)) in &seen.tf {
        println!(
            "  /tf {parent} -> {child}: [{:.4}, {:.4}, {:.4}] m, q [{:.3}, {:.3}, {:.3}, {:.3}]",
            t.t[0], t.t[1], t.t[2], t.q[0], t.q[1], t.q[2], t.q[3]
        );
    }
    for e in seen.entities.values() {
        for a in &e.arrows {
            let p = pose(a.pose);
            println!(
                "  /scene {} arrow in {} at [{:.4}, {:.4}, {:.4}] along [{:.3}, {:.3}, {:.3}], shaft {:.4} m",
                e.id,
                e.frame_id,
                p.t[0],
                p.t[1],
                p.t[2],
                p.rotate([1.0, 0.0, 0.0])[0],
                p.rotate([1.0, 0.0, 0.0])[1],
                p.rotate([1.0, 0.0, 0.0])[2],
                a.shaft_length
            );
        }
    }
    draw(&seen, &out, &note)?;
    println!("wrote {out}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::Transform;

    #[test]
    fn transforms_rotate_translate_and_compose() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        // 90° about z, then 1 m along x.
        let a = Transform {
            t: [1.0, 0.0, 0.0],
            q: [0.0, 0.0, h, h],
        };
        let p = a.apply([1.0, 0.0, 0.0]);
        assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 1.0).abs() < 1e-12 && p[2].abs() < 1e-12);
        // a ∘ a: 180° about z; the point goes through a twice.
        let aa = a.then(&a);
        let twice = a.apply(a.apply([1.0, 0.0, 0.0]));
        let once = aa.apply([1.0, 0.0, 0.0]);
        for k in 0..3 {
            assert!((twice[k] - once[k]).abs() < 1e-12, "{twice:?} {once:?}");
        }
        assert!((aa.q[3]).abs() < 1e-12 && (aa.q[2].abs() - 1.0).abs() < 1e-12);
    }
}
