//! The only two things the monitor can send: a task goal for the controller and a disturbance
//! for the simulated plant. Operator JSON is parsed strictly and checked here, then checked
//! again by the message's own [`BusMessage::validate`](handsync_bus::BusMessage::validate).

use crate::error::{MonitorError, MonitorResult};
use handsync_bus::BusMessage;
use handsync_proto::v1::{Disturbance, DisturbanceKind, Finger, Quat, TaskGoal, Vec3};
use serde::Deserialize;

/// Longest disturbance accepted, seconds.
pub const MAX_DURATION_S: f64 = 60.0;
/// Largest force or displacement component accepted.
pub const MAX_VECTOR: f64 = 100.0;

/// A command ready to publish.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// On `task/goal`.
    Goal(TaskGoal),
    /// On `sim/disturbance`.
    Disturbance(Disturbance),
}

impl Command {
    /// What it is, for replies and logs.
    pub fn describe(&self) -> String {
        match self {
            Command::Goal(g) => format!("task goal {:?} (z^d {})", g.name, g.z_desired),
            Command::Disturbance(d) => format!(
                "disturbance {}",
                DisturbanceKind::try_from(d.kind)
                    .map(|k| k.as_str_name())
                    .unwrap_or("?")
            ),
        }
    }
}

/// `POST /api/goal` body.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalRequest {
    /// Goal name ("ready", "grasp", "rotate", ...).
    pub name: String,
    /// z^d ∈ [0, 1].
    pub z_desired: f64,
    /// Object target position, metres.
    #[serde(default)]
    pub object_target_position: Option<[f64; 3]>,
    /// Object target orientation (w, x, y, z); normalised here.
    #[serde(default)]
    pub object_target_orientation: Option<[f64; 4]>,
}

/// `POST /api/disturbance` body.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceRequest {
    /// `block_finger`, `push_object`, `pull_finger`, `hang_pendulum`, `shift_mass`, `clear`.
    pub kind: String,
    /// `index`/`ff`, `middle`/`mf`, `ring`/`rf`, `thumb`/`th` (block and pull need one).
    #[serde(default)]
    pub finger: Option<String>,
    /// Seconds.
    #[serde(default)]
    pub duration_s: f64,
    /// Force (N) or displacement (m), by kind.
    #[serde(default)]
    pub vector: Option<[f64; 3]>,
    /// Pendulum mass as a fraction of the object's.
    #[serde(default)]
    pub mass_fraction: f64,
}

fn bad(why: impl Into<String>) -> MonitorError {
    MonitorError::InvalidCommand(why.into())
}

fn finite(name: &str, v: &[f64]) -> MonitorResult<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(bad(format!("{name} must be finite")))
    }
}

fn vec3(v: [f64; 3]) -> Vec3 {
    v.into()
}

/// Parses and checks a goal body.
pub fn parse_goal(body: &[u8]) -> MonitorResult<Command> {
    let r: GoalRequest = serde_json::from_slice(body).map_err(|e| bad(e.to_string()))?;
    handsync_bus::check_part(&r.name)
        .map_err(|_| bad("name must be one plain word (no '/', wildcard or space)".to_string()))?;
    if r.name.len() > 64 {
        return Err(bad("name is longer than 64 characters"));
    }
    finite("z_desired", &[r.z_desired])?;
    if !(0.0..=1.0).contains(&r.z_desired) {
        return Err(bad(format!("z_desired {} is outside [0, 1]", r.z_desired)));
    }
    if let Some(p) = r.object_target_position {
        finite("object_target_position", &p)?;
    }
    let orientation = match r.object_target_orientation {
        Some(q) => {
            finite("object_target_orientation", &q)?;
            let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if n < 1e-6 {
                return Err(bad("object_target_orientation is a zero quaternion"));
            }
            Some(Quat {
                w: q[0] / n,
                x: q[1] / n,
                y: q[2] / n,
                z: q[3] / n,
            })
        }
        None => None,
    };
    let goal = TaskGoal {
        header: None,
        z_desired: r.z_desired,
        object_target_position: r.object_target_position.map(vec3),
        object_target_orientation: orientation,
        fingers: vec![],
        name: r.name,
        start_stamp_ns: 0,
    };
    goal.validate().map_err(bad)?;
    Ok(Command::Goal(goal))
}

fn parse_kind(s: &str) -> MonitorResult<DisturbanceKind> {
    Ok(match s {
        "block_finger" => DisturbanceKind::BlockFinger,
        "push_object" => DisturbanceKind::PushObject,
        "pull_finger" => DisturbanceKind::PullFinger,
        "hang_pendulum" => DisturbanceKind::HangPendulum,
        "shift_mass" => DisturbanceKind::ShiftMass,
        "clear" => DisturbanceKind::Clear,
        other => {
            return Err(bad(format!(
                "unknown disturbance kind {other:?} (block_finger, push_object, pull_finger, hang_pendulum, shift_mass, clear)"
            )));
        }
    })
}

/// Parses and checks a disturbance body.
pub fn parse_disturbance(body: &[u8]) -> MonitorResult<Command> {
    let r: DisturbanceRequest = serde_json::from_slice(body).map_err(|e| bad(e.to_string()))?;
    let kind = parse_kind(&r.kind)?;
    let finger = match r.finger.as_deref() {
        Some(f) => handsync_bus::parse_finger(f)
            .ok_or_else(|| bad(format!("unknown finger {f:?} (index, middle, ring, thumb)")))?,
        None => Finger::Unspecified,
    };
    if matches!(
        kind,
        DisturbanceKind::BlockFinger | DisturbanceKind::PullFinger
    ) && finger == Finger::Unspecified
    {
        return Err(bad(format!("{} needs a finger", r.kind)));
    }
    finite("duration_s", &[r.duration_s])?;
    if !(0.0..=MAX_DURATION_S).contains(&r.duration_s) {
        return Err(bad(format!(
            "duration_s {} is outside [0, {MAX_DURATION_S}]",
            r.duration_s
        )));
    }
    let vector = r.vector.unwrap_or([0.0; 3]);
    finite("vector", &vector)?;
    if vector.iter().any(|x| x.abs() > MAX_VECTOR) {
        return Err(bad(format!(
            "vector components must be within ±{MAX_VECTOR}"
        )));
    }
    finite("mass_fraction", &[r.mass_fraction])?;
    if !(0.0..=10.0).contains(&r.mass_fraction) {
        return Err(bad("mass_fraction must be within [0, 10]"));
    }
    let d = Disturbance {
        header: None,
        kind: kind as i32,
        finger: finger as i32,
        duration_s: r.duration_s,
        vector: Some(vec3(vector)),
        mass_fraction: r.mass_fraction,
        frame: String::new(),
    };
    d.validate().map_err(bad)?;
    Ok(Command::Disturbance(d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goals() {
        let Command::Goal(g) = parse_goal(
            br#"{"name":"rotate","z_desired":0.7,"object_target_position":[0,0.1,0.2],"object_target_orientation":[2,0,0,0]}"#,
        )
        .unwrap() else {
            panic!("a goal")
        };
        assert_eq!(g.name, "rotate");
        assert_eq!(g.object_target_orientation.unwrap().w, 1.0, "normalised");
        assert_eq!(g.object_target_position.unwrap().z, 0.2);
        for (body, why) in [
            (&br#"{"name":"a","z_desired":1.5}"#[..], "outside [0, 1]"),
            (br#"{"name":"a b","z_desired":0.5}"#, "plain word"),
            (br#"{"name":"a","z_desired":0.5,"x":1}"#, "unknown field"),
            (br#"{"name":"a"}"#, "z_desired"),
            (br#"not json"#, "expected"),
            (
                br#"{"name":"a","z_desired":0.5,"object_target_orientation":[0,0,0,0]}"#,
                "zero quaternion",
            ),
        ] {
            let e = parse_goal(body).unwrap_err().to_string();
            assert!(e.contains(why), "{e} should mention {why}");
        }
    }

    #[test]
    fn disturbances() {
        let Command::Disturbance(d) =
            parse_disturbance(br#"{"kind":"push_object","duration_s":0.5,"vector":[1,0,0]}"#)
                .unwrap()
        else {
            panic!("a disturbance")
        };
        assert_eq!(d.kind, DisturbanceKind::PushObject as i32);
        assert_eq!(d.vector.unwrap().x, 1.0);
        let c =
            parse_disturbance(br#"{"kind":"block_finger","finger":"th","duration_s":2}"#).unwrap();
        assert_eq!(c.describe(), "disturbance DISTURBANCE_KIND_BLOCK_FINGER");
        let Command::Disturbance(d) = c else { panic!() };
        assert_eq!(d.finger, Finger::Thumb as i32);
        assert!(parse_disturbance(br#"{"kind":"clear"}"#).is_ok());
        for (body, why) in [
            (&br#"{"kind":"explode"}"#[..], "unknown disturbance kind"),
            (br#"{"kind":"block_finger"}"#, "needs a finger"),
            (
                br#"{"kind":"pull_finger","finger":"pinky"}"#,
                "unknown finger",
            ),
            (br#"{"kind":"clear","duration_s":1000}"#, "outside"),
            (br#"{"kind":"clear","vector":[1e9,0,0]}"#, "within"),
            (br#"{"kind":"clear","mass_fraction":-1}"#, "mass_fraction"),
        ] {
            let e = parse_disturbance(body).unwrap_err().to_string();
            assert!(e.contains(why), "{e} should mention {why}");
        }
    }
}
