//! The joint mapping between handsync and an Allegro hand under ROS 2, by joint **name**.
//!
//! handsync's 16 values (`pb::JointState.position`, `pb::TorqueCommand.torque`, …) are
//! finger-major in the controller's finger order: index (ff) 0–3, middle (mf) 4–7, ring (rf)
//! 8–11, thumb (th) 12–15, each finger base → tip (`handsync_hand::Finger`,
//! `handsync_bus::FINGERS`).
//!
//! Wonik's `allegro_hand_ros2` names the joints `<prefix>joint<F><J>`: `J` the joint of the
//! finger, 0 (base) … 3 (distal), `F` the finger. Which finger `F` is depends on the stack:
//!
//! | handsync index | finger | `--finger-order thumb-first` (default) | `index-first` |
//! |---|---|---|---|
//! | 0–3   | index  | `joint10`–`joint13` | `joint00`–`joint03` |
//! | 4–7   | middle | `joint20`–`joint23` | `joint10`–`joint13` |
//! | 8–11  | ring   | `joint30`–`joint33` | `joint20`–`joint23` |
//! | 12–15 | thumb  | `joint00`–`joint03` | `joint30`–`joint33` |
//!
//! `thumb-first` is `allegro_hand_ros2`'s own table (its hardware READMEs: thumb `joint0J`,
//! index `joint1J`, middle `joint2J`, ring `joint3J`; V4 uses the prefix `ah_`, a
//! `device_prefix` such as `left_` is prepended). `index-first` is the numbering of the older
//! ROS 1 driver (`joint_0.0` … `joint_15.0`: index, middle, ring, thumb) carried over to the
//! two-digit names, for a stack that did so.
//!
//! An incoming `JointState` may list the joints in any order: each value goes where its name
//! says. The outgoing effort command is one value per controller joint in the controller's
//! `joints` order, by default `joint00, joint01, … joint33` (sorted, as `allegro_hand_ros2`'s
//! controller YAMLs list them); [`JointMap::with_command_joints`] sets another.

use crate::error::MapError;
use crate::msgs::{self, Float64MultiArray};
use handsync_proto::v1 as pb;

/// Joints of the hand.
pub const NUM_JOINTS: usize = 16;
/// Joints of one finger.
pub const JOINTS_PER_FINGER: usize = 4;

/// Which finger the first digit of `jointFJ` numbers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum FingerOrder {
    /// `joint0J` thumb, `1J` index, `2J` middle, `3J` ring (`allegro_hand_ros2`).
    #[default]
    ThumbFirst,
    /// `joint0J` index, `1J` middle, `2J` ring, `3J` thumb (ROS 1 driver numbering).
    IndexFirst,
}

impl std::str::FromStr for FingerOrder {
    type Err = MapError;
    fn from_str(s: &str) -> Result<Self, MapError> {
        match s {
            "thumb-first" => Ok(Self::ThumbFirst),
            "index-first" => Ok(Self::IndexFirst),
            _ => Err(MapError::Config(format!(
                "finger order {s:?}: expected thumb-first or index-first"
            ))),
        }
    }
}

impl FingerOrder {
    /// The ROS finger digit `F` of handsync's finger `f` (0 index, 1 middle, 2 ring, 3 thumb).
    fn ros_finger(self, f: usize) -> usize {
        match self {
            Self::ThumbFirst => (f + 1) % 4,
            Self::IndexFirst => f,
        }
    }
}

/// The name mapping of one hand: prefix, finger order, the controller's joint order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JointMap {
    prefix: String,
    /// `names[i]`: the ROS name of handsync joint `i`.
    names: Vec<String>,
    /// `command[k]`: the handsync joint of the controller's `k`-th joint.
    command: Vec<usize>,
}

impl JointMap {
    /// The mapping for joints named `<prefix>jointFJ` in `order`; the controller's joints in
    /// sorted order. The prefix may be empty; it must not hold whitespace or `/`.
    pub fn new(prefix: &str, order: FingerOrder) -> Result<Self, MapError> {
        if prefix.contains(|c: char| c.is_whitespace() || c == '/') {
            return Err(MapError::Config(format!(
                "joint prefix {prefix:?} holds whitespace or '/'"
            )));
        }
        let names: Vec<String> = (0..NUM_JOINTS)
            .map(|i| {
                let f = order.ros_finger(i / JOINTS_PER_FINGER);
                format!("{prefix}joint{f}{}", i % JOINTS_PER_FINGER)
            })
            .collect();
        let mut sorted: Vec<usize> = (0..NUM_JOINTS).collect();
        sorted.sort_by(|&a, &b| names[a].cmp(&names[b]));
        Ok(Self {
            prefix: prefix.to_string(),
            names,
            command: sorted,
        })
    }

    /// The same mapping with the controller's joints in the order given (its `joints`
    /// parameter): all 16 names, each once.
    pub fn with_command_joints<S: AsRef<str>>(mut self, joints: &[S]) -> Result<Self, MapError> {
        self.command = self.indices(joints.iter().map(AsRef::as_ref))?;
        Ok(self)
    }

    /// The ROS name of handsync joint `i` (0 … 15).
    pub fn ros_name(&self, i: usize) -> Option<&str> {
        self.names.get(i).map(String::as_str)
    }

    /// The controller's joint names, in its order (what its `joints` parameter must list).
    pub fn command_joints(&self) -> Vec<&str> {
        self.command
            .iter()
            .map(|&i| self.names[i].as_str())
            .collect()
    }

    /// The handsync index of the ROS joint `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The handsync index of each name; every joint exactly once.
    fn indices<'a>(&self, names: impl Iterator<Item = &'a str>) -> Result<Vec<usize>, MapError> {
        let mut seen = [false; NUM_JOINTS];
        let mut out = Vec::with_capacity(NUM_JOINTS);
        for name in names {
            let i = self.index_of(name).ok_or_else(|| MapError::UnknownJoint {
                name: name.to_string(),
                prefix: self.prefix.clone(),
            })?;
            if std::mem::replace(&mut seen[i], true) {
                return Err(MapError::DuplicateJoint(name.to_string()));
            }
            out.push(i);
        }
        if let Some(missing) = seen.iter().position(|s| !s) {
            return Err(MapError::MissingJoint(self.names[missing].clone()));
        }
        Ok(out)
    }

    /// A ROS `JointState` (any joint order) as handsync's: values moved to handsync's order,
    /// the ROS stamp as the header's (wall clock; none when the stamp is zero). Position and
    /// velocity are required for every joint, effort is optional (empty or 16).
    pub fn joint_state_from_ros(&self, js: &msgs::JointState) -> Result<pb::JointState, MapError> {
        if js.name.len() != NUM_JOINTS {
            return Err(MapError::WrongSize {
                what: "name",
                got: js.name.len(),
                expected: NUM_JOINTS,
            });
        }
        let at = self.indices(js.name.iter().map(String::as_str))?;
        let reorder = |what: &'static str, v: &[f64]| -> Result<Vec<f64>, MapError> {
            if v.len() != NUM_JOINTS {
                return Err(MapError::WrongSize {
                    what,
                    got: v.len(),
                    expected: NUM_JOINTS,
                });
            }
            let mut out = vec![0.0; NUM_JOINTS];
            for (k, (&x, &i)) in v.iter().zip(&at).enumerate() {
                if !x.is_finite() {
                    return Err(MapError::NonFinite {
                        what,
                        index: k,
                        value: x,
                    });
                }
                out[i] = x;
            }
            Ok(out)
        };
        let position = reorder("position", &js.position)?;
        let velocity = reorder("velocity", &js.velocity)?;
        let measured_torque = if js.effort.is_empty() {
            Vec::new()
        } else {
            reorder("effort", &js.effort)?
        };
        let header = js
            .header
            .stamp
            .to_ns()
            .filter(|&ns| ns > 0)
            .map(|ns| pb::Header {
                stamp_ns: ns,
                clock: pb::Clock::Wall as i32,
                ..Default::default()
            });
        Ok(pb::JointState {
            header,
            position,
            velocity,
            measured_torque,
            wrist_angle: 0.0,
        })
    }

    /// handsync's joint state as a ROS `JointState`, names in handsync's order (what a
    /// simulated hand would publish to ROS; the tests' reference direction).
    pub fn joint_state_to_ros(&self, js: &pb::JointState) -> Result<msgs::JointState, MapError> {
        check16("position", &js.position)?;
        check16("velocity", &js.velocity)?;
        if !js.measured_torque.is_empty() {
            check16("measured_torque", &js.measured_torque)?;
        }
        Ok(msgs::JointState {
            header: msgs::Header {
                stamp: msgs::Time::from_ns(js.header.as_ref().map_or(0, |h| h.stamp_ns)),
                frame_id: String::new(),
            },
            name: self.names.clone(),
            position: js.position.clone(),
            velocity: js.velocity.clone(),
            effort: js.measured_torque.clone(),
        })
    }

    /// A handsync torque command as the effort controller's `Float64MultiArray`: one value per
    /// controller joint in its order, no layout.
    pub fn command_to_ros(&self, cmd: &pb::TorqueCommand) -> Result<Float64MultiArray, MapError> {
        check16("torque", &cmd.torque)?;
        Ok(Float64MultiArray {
            dim: Vec::new(),
            data_offset: 0,
            data: self.command.iter().map(|&i| cmd.torque[i]).collect(),
        })
    }

    /// [`Self::command_to_ros`] with each torque first clamped into `limits` (handsync's
    /// order); also the number of values clamped. Wrong sizes and NaN/∞ are refused, never
    /// clamped.
    pub fn command_to_ros_limited(
        &self,
        cmd: &pb::TorqueCommand,
        limits: &TorqueLimits,
    ) -> Result<(Float64MultiArray, usize), MapError> {
        check16("torque", &cmd.torque)?;
        let mut tau = cmd.torque.clone();
        let clamped = limits.clamp(&mut tau);
        Ok((
            Float64MultiArray {
                dim: Vec::new(),
                data_offset: 0,
                data: self.command.iter().map(|&i| tau[i]).collect(),
            },
            clamped,
        ))
    }

    /// The controller's command back in handsync's order (the tests' reference direction).
    pub fn command_from_ros(&self, cmd: &Float64MultiArray) -> Result<Vec<f64>, MapError> {
        check16("data", &cmd.data)?;
        let mut out = vec![0.0; NUM_JOINTS];
        for (&x, &i) in cmd.data.iter().zip(&self.command) {
            out[i] = x;
        }
        Ok(out)
    }
}

/// 16 finite values.
fn check16(what: &'static str, v: &[f64]) -> Result<(), MapError> {
    if v.len() != NUM_JOINTS {
        return Err(MapError::WrongSize {
            what,
            got: v.len(),
            expected: NUM_JOINTS,
        });
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(MapError::NonFinite {
            what,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

/// Per-joint torque ranges (lower, upper; N·m) in handsync's order: what a command sent to the
/// hand is clamped into, as the simulated plant clamps into its motors' `ctrlrange`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueLimits([(f64, f64); NUM_JOINTS]);

impl TorqueLimits {
    /// Limits from 16 ranges; each must be finite with `lower ≤ 0 ≤ upper` (zero torque is
    /// always allowed: the watchdog sends it).
    pub fn new(ranges: [(f64, f64); NUM_JOINTS]) -> Result<Self, MapError> {
        if let Some((j, (lo, hi))) = ranges
            .iter()
            .enumerate()
            .find(|(_, (lo, hi))| !(lo.is_finite() && hi.is_finite() && *lo <= 0.0 && 0.0 <= *hi))
        {
            return Err(MapError::Config(format!(
                "torque range of joint {j}: [{lo}, {hi}] must be finite and hold 0"
            )));
        }
        Ok(Self(ranges))
    }

    /// `|τ| ≤ limit` on every joint.
    pub fn symmetric(limit: f64) -> Result<Self, MapError> {
        Self::new([(-limit, limit); NUM_JOINTS])
    }

    /// These limits tightened to `|τ| ≤ max` (never widened).
    pub fn capped(self, max: f64) -> Result<Self, MapError> {
        if !(max.is_finite() && max >= 0.0) {
            return Err(MapError::Config(format!(
                "torque cap {max}: must be finite and ≥ 0"
            )));
        }
        Ok(Self(self.0.map(|(lo, hi)| (lo.max(-max), hi.min(max)))))
    }

    /// The range of handsync joint `i`.
    pub fn range(&self, i: usize) -> (f64, f64) {
        self.0[i]
    }

    /// Clamps `tau` (handsync's order; at most 16 values are touched) into the ranges (a NaN
    /// becomes 0); the number of values changed.
    pub fn clamp(&self, tau: &mut [f64]) -> usize {
        let mut n = 0;
        for (t, &(lo, hi)) in tau.iter_mut().zip(&self.0) {
            let c = if t.is_nan() { 0.0 } else { t.clamp(lo, hi) };
            if c != *t {
                *t = c;
                n += 1;
            }
        }
        n
    }
}
