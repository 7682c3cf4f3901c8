//! The demonstration teacher: a scripted person rolling the cuboid in the hand by finger
//! gaiting (Section VII-D, Fig. 16), played kinematically on the simulated hand
//! ([`crate::Plant::pose_kinematically`]) so that the sim can be recorded as the paper's
//! kinesthetic demonstrations were (Appendix D: object pose and fingertips by motion capture,
//! fingertip pressures).
//!
//! The teacher drives the object pose and the fingertip sites; the hand's joints follow by
//! inverse kinematics ([`ik`]) and the pressures are whatever MuJoCo's contacts give for the
//! scripted press depth. Fingertips touch the cuboid's surface ([`surface`]): a site at
//! distance r − δ from the surface (r = the fingertip capsule's radius, δ the press depth
//! of the phase). The script ([`script`]) is a data source only: nothing of it reaches a
//! plan except through the segmenter; its phase labels are published for judging a
//! segmentation (Hamming error).

mod ik;
mod script;
mod surface;

pub use ik::{IkSettings, solve as fingertip_ik};
pub use script::{Phase, Script, ScriptSettings, TeacherPhase, min_jerk};
pub use surface::BoxSurface;

use handsync_hand::{Finger, HandModel};
use nalgebra::{Isometry3, SVector, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::SimError;
use crate::objects::ObjectKind;

/// Where the teacher puts each fingertip site at the start, palm frame (m; model order index,
/// middle, ring, thumb): index, middle and ring on the cuboid's face towards the fingertips,
/// the thumb on the face towards the wrist, opposing the index. The three fingers' contacts
/// are not in a line: index and ring 15 mm beyond the cuboid's centre (x 0.055), the middle
/// 12 mm on the palm's side, so that with the thumb away the cuboid (fingers down, gravity
/// along the palm's z) rests on a triangle around its centre of mass. The middle and ring slide
/// on the face as it turns, the index turns with it (by ≈ 9 mm towards the palm over 20°), so
/// the triangle still holds the centre when the thumb lets go after a roll. Every point is
/// reachable through a ±30° roll (test `every_frame_of_a_demonstration_is_reachable`).
pub const HOME_SITES: [[f64; 3]; 4] = [
    [0.070, -0.03, 0.072],
    [0.043, 0.0, 0.072],
    [0.070, 0.03, 0.072],
    [0.065, -0.02, -0.002],
];

/// How far an updating finger lifts off the surface at mid-motion (m).
pub const LIFT_M: f64 = 0.010;

/// Press depths change between phases over this long (s).
const PRESS_RAMP_S: f64 = 0.04;

/// One frame of the demonstration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeacherFrame {
    /// Time in the demonstration (s).
    pub time: f64,
    /// Hand joints (model order ff mf rf th).
    pub hand_q: [f64; 16],
    /// The object's pose in the palm frame.
    pub object_in_palm: Isometry3<f64>,
    /// The script's phase (the ground-truth segment).
    pub phase: TeacherPhase,
    /// The rolling task, from 0.
    pub task: usize,
    /// The largest fingertip IK residual of the frame (m).
    pub ik_residual: f64,
}

/// An object-frame contact: surface point and outward normal.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Anchor {
    point: Vector3<f64>,
    normal: Unit<Vector3<f64>>,
}

/// The scripted demonstrator of finger-gaiting on the cuboid.
pub struct RollingTeacher {
    script: Script,
    hand: HandModel,
    surface: BoxSurface,
    object_start: Isometry3<f64>,
    /// Roll axis (palm frame) through the object centre: the palm's −y.
    axis: Unit<Vector3<f64>>,
    tip_radius: [f64; 4],
    homes: [Vector3<f64>; 4],
    /// Per phase: thumb's and index's object-frame contacts at its start.
    anchors: Vec<[Anchor; 4]>,
    q: [SVector<f64, 4>; 4],
    ik: IkSettings,
    drift_m: f64,
}

impl RollingTeacher {
    /// The teacher for `object` (only the cuboid rolls) starting at `object_start` (palm
    /// frame), with the hand's kinematics `hand` and its first guess `q0` (model order).
    pub fn new(
        settings: &ScriptSettings,
        hand: HandModel,
        object: ObjectKind,
        object_start: Isometry3<f64>,
        q0: &[f64; 16],
    ) -> Result<RollingTeacher, SimError> {
        let ObjectKind::Cuboid = object else {
            return Err(SimError::Config(format!(
                "the finger-gaiting teacher rolls the cuboid, not the {}",
                object.name()
            )));
        };
        let surface = BoxSurface {
            half: Vector3::new(0.025, 0.025, 0.045),
        };
        let script = Script::new(settings);
        let tip_radius = Finger::ALL.map(|f| hand.fingertip_capsule(f).radius);
        let q = std::array::from_fn(|i| SVector::from_fn(|k, _| q0[4 * i + k]));
        let mut teacher = RollingTeacher {
            script,
            hand,
            surface,
            object_start,
            // −y: the fingertips' distal hemispheres keep facing the faces they touch as the
            // cuboid turns (about +y the index's capsule side meets the tilted face after
            // ≈ 30° and its contact force grows several-fold).
            axis: -Vector3::y_axis(),
            tip_radius,
            homes: HOME_SITES.map(Vector3::from),
            anchors: Vec::new(),
            q,
            ik: IkSettings::default(),
            drift_m: 0.0007,
        };
        teacher.anchors = teacher.plan_anchors();
        // Settle the IK on the first frame.
        teacher.ik.max_iterations = 500;
        teacher.frame(0.0);
        teacher.ik.max_iterations = IkSettings::default().max_iterations;
        Ok(teacher)
    }

    /// The script the teacher follows.
    pub fn script(&self) -> &Script {
        &self.script
    }

    /// The demonstration's length (s).
    pub fn duration(&self) -> f64 {
        self.script.duration()
    }

    /// The object pose (palm frame) at roll θ and time t: the start pose rolled about the
    /// palm's −y axis through its centre, the centre drifting by under a millimetre as a
    /// person's hand would.
    pub fn object_pose(&self, theta: f64, t: f64) -> Isometry3<f64> {
        let tau = std::f64::consts::TAU;
        let drift = self.drift_m
            * Vector3::new(
                (tau * 0.3 * t).sin(),
                (tau * 0.2 * t + 1.0).sin(),
                (tau * 0.25 * t).cos() - 1.0,
            );
        let roll = UnitQuaternion::from_axis_angle(&self.axis, theta);
        Isometry3::from_parts(
            Translation3::from(self.object_start.translation.vector + drift),
            roll * self.object_start.rotation,
        )
    }

    /// The contact a finger at its home takes on the object at `pose`.
    fn home_anchor(&self, finger: usize, pose: &Isometry3<f64>) -> Anchor {
        let local = pose
            .inverse_transform_point(&self.homes[finger].into())
            .coords;
        let (point, normal) = self.surface.nearest(&local);
        Anchor { point, normal }
    }

    fn plan_anchors(&self) -> Vec<[Anchor; 4]> {
        let phases = &self.script.phases;
        let first = self.object_pose(0.0, 0.0);
        let mut current: [Anchor; 4] = std::array::from_fn(|i| self.home_anchor(i, &first));
        let mut out = Vec::with_capacity(phases.len());
        for p in phases {
            out.push(current);
            if let Some(f) = p.kind.updating_finger() {
                let end = self.object_pose(p.theta_start, p.start + p.duration);
                current[f] = self.home_anchor(f, &end);
            }
        }
        out
    }

    /// Press depth of `finger` at time t: the phase's, ramped from the previous phase's.
    fn press(&self, k: usize, finger: usize, t: f64) -> f64 {
        let p = &self.script.phases[k];
        let now = p.press[finger];
        if k == 0 {
            return now;
        }
        let before = self.script.phases[k - 1].press[finger];
        let w = ((t - p.start) / PRESS_RAMP_S).clamp(0.0, 1.0);
        before + (now - before) * w
    }

    /// The updating finger's site (object frame) on its way from contact `a` to contact `b`
    /// at progress s: the sites a distance `out` off the surface at both ends, interpolated
    /// around the object's long axis (its z, minimum jerk), then kept at least
    /// `out` + [`LIFT_M`]·sin²(πs) from the surface (the fingertip sphere rolls over an edge
    /// instead of jumping across it; no jump in velocity at release or contact).
    fn updating_site(&self, a: &Anchor, b: &Anchor, out: f64, s: f64) -> Vector3<f64> {
        let sa = a.point + a.normal.into_inner() * out;
        let sb = b.point + b.normal.into_inner() * out;
        let polar = |p: &Vector3<f64>| (p.x.hypot(p.y), p.y.atan2(p.x));
        let ((ra, fa), (rb, fb)) = (polar(&sa), polar(&sb));
        let mut df = fb - fa;
        while df > std::f64::consts::PI {
            df -= std::f64::consts::TAU;
        }
        while df < -std::f64::consts::PI {
            df += std::f64::consts::TAU;
        }
        let m = min_jerk(s);
        let (r, f) = (ra + (rb - ra) * m, fa + df * m);
        let p = Vector3::new(r * f.cos(), r * f.sin(), sa.z + (sb.z - sa.z) * m);
        let clearance = out + LIFT_M * (std::f64::consts::PI * s).sin().powi(2);
        let (q, n) = self.surface.nearest(&p);
        let off = (p - q).dot(&n);
        if off < clearance {
            q + n.into_inner() * clearance
        } else {
            p
        }
    }

    /// The smallest distance between the finger's tip capsule and the cuboid's surface (m;
    /// negative: pressed in), at the finger's current joints and the object at `pose`.
    fn capsule_clearance(&self, finger: usize, pose: &Isometry3<f64>) -> f64 {
        let f = Finger::ALL[finger];
        let tip = self.hand.fingertip_pose(f, &self.q[finger]);
        let cap = self.hand.fingertip_capsule(f);
        (0..=6)
            .map(|k| {
                let u = -1.0 + k as f64 / 3.0;
                let local = cap.center + cap.axis.into_inner() * (u * cap.half_length);
                let palm = tip.transform_point(&local.into());
                let p = pose.inverse_transform_point(&palm).coords;
                self.surface.signed_distance(&p) - cap.radius
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The frame at time t (s from the start of the demonstration).
    pub fn frame(&mut self, t: f64) -> TeacherFrame {
        let (k, s) = self.script.locate(t);
        let phase = self.script.phases[k];
        let theta = phase.theta_start + phase.step * min_jerk(s);
        let pose = self.object_pose(theta, t);
        let mut hand_q = [0.0; 16];
        let mut worst: f64 = 0.0;
        for finger in 0..4 {
            let press = self.press(k, finger, t);
            let out = self.tip_radius[finger] - press;
            let at = |a: Anchor| a.point + a.normal.into_inner() * out;
            let site_local = match finger {
                // Middle and ring support the object, sliding on it.
                1 | 2 => at(self.home_anchor(finger, &pose)),
                _ if phase.kind.updating_finger() == Some(finger) => {
                    let next = self
                        .anchors
                        .get(k + 1)
                        .map(|a| a[finger])
                        .unwrap_or_else(|| {
                            self.home_anchor(
                                finger,
                                &self.object_pose(phase.theta_start, phase.start + phase.duration),
                            )
                        });
                    self.updating_site(&self.anchors[k][finger], &next, out, s)
                }
                _ => at(self.anchors[k][finger]),
            };
            let f = Finger::ALL[finger];
            let outward = pose.rotation * self.surface.nearest(&site_local).1.into_inner();
            let mut target = pose.transform_point(&site_local.into()).coords;
            let mut residual = fingertip_ik(&self.hand, f, &target, &mut self.q[finger], &self.ik);
            // The press depth is the capsule's, wherever it touches: when another part of the
            // fingertip (its cylinder) reaches deeper than the site's sphere, back off.
            for _ in 0..3 {
                let excess = -press - self.capsule_clearance(finger, &pose);
                if excess < 1e-4 {
                    break;
                }
                target += outward * excess;
                residual = fingertip_ik(&self.hand, f, &target, &mut self.q[finger], &self.ik);
            }
            worst = worst.max(residual);
            for j in 0..4 {
                hand_q[4 * finger + j] = self.q[finger][j];
            }
        }
        TeacherFrame {
            time: t,
            hand_q,
            object_in_palm: pose,
            phase: phase.kind,
            task: phase.task,
            ik_residual: worst,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{PREGRASP_Q, default_object_pose};

    fn teacher(seed: u64) -> RollingTeacher {
        RollingTeacher::new(
            &ScriptSettings {
                seed,
                ..Default::default()
            },
            HandModel::allegro_left(),
            ObjectKind::Cuboid,
            default_object_pose(ObjectKind::Cuboid),
            &PREGRASP_Q,
        )
        .expect("cuboid teacher")
    }

    #[test]
    fn every_frame_of_a_demonstration_is_reachable() {
        for seed in 0..3 {
            let mut t = teacher(seed);
            let n = (t.duration() / 0.002) as usize;
            let mut last = t.frame(0.0);
            for i in 1..=n {
                let f = t.frame(i as f64 * 0.002);
                assert!(
                    f.ik_residual < 1e-3,
                    "seed {seed} t {} residual {}",
                    f.time,
                    f.ik_residual
                );
                // Joints move continuously (no IK flips): under 0.05 rad per 2 ms.
                let (joint, jump) = (0..16)
                    .map(|j| (j, (f.hand_q[j] - last.hand_q[j]).abs()))
                    .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
                assert!(
                    jump < 0.05,
                    "seed {seed} t {} ({:?}, task {}): joint {joint} jumps {jump} rad",
                    f.time,
                    f.phase,
                    f.task
                );
                last = f;
            }
        }
    }

    #[test]
    fn the_object_rolls_by_the_steps_and_fingers_follow_the_script() {
        let mut t = teacher(1);
        let total: f64 = t.script().phases.iter().map(|p| p.step).sum();
        let end = t.frame(t.duration());
        let start = default_object_pose(ObjectKind::Cuboid);
        let rolled = start.rotation.angle_to(&end.object_in_palm.rotation);
        assert!(
            (rolled - total).abs() < 1e-6,
            "rolled {rolled}, script {total}"
        );
        // Mid thumb-updating, the thumb is lifted; the index touches.
        let p = t.script().phases[1];
        let f = t.frame(p.start + 0.5 * p.duration);
        assert_eq!(f.phase, TeacherPhase::ThumbUpdating);
        let hand = HandModel::allegro_left();
        let local = |finger: Finger| {
            let q = SVector::<f64, 4>::from_fn(|k, _| f.hand_q[4 * finger.index() + k]);
            let site = hand.fingertip_position(finger, &q);
            let p = f
                .object_in_palm
                .inverse_transform_point(&site.into())
                .coords;
            let (s, _) = t.surface.nearest(&p);
            (p - s).norm()
        };
        assert!(
            local(Finger::Thumb) > 0.012 + 0.008,
            "thumb {}",
            local(Finger::Thumb)
        );
        assert!(
            local(Finger::Index) < 0.012,
            "index {}",
            local(Finger::Index)
        );
    }

    #[test]
    fn only_the_cuboid_rolls() {
        assert!(
            RollingTeacher::new(
                &ScriptSettings::default(),
                HandModel::allegro_left(),
                ObjectKind::Baseball,
                default_object_pose(ObjectKind::Baseball),
                &PREGRASP_Q,
            )
            .is_err()
        );
    }
}
