//! The re-solve step the grasp service runs on every new contact set: contact observations →
//! validated [`GraspProblem`] → force-closure LP (Eq. 15, clarabel updated in place) → the
//! attractors x⁽²⁾ of Eq. 16 or Eq. 17. No bus here; the service binary maps messages to and
//! from these types.

use std::time::{Duration, Instant};

use nalgebra::{DMatrix, Vector3};

use crate::attractor::{ObjectTwist, Stiffness, grasp_attractor, manipulation_attractor};
use crate::contact_frame::ContactFrame;
use crate::error::{GraspError, check_finite, check_positive};
use crate::friction::{Friction, FrictionPyramid};
use crate::outcome::{GraspOutcome, SolveTiming};
use crate::problem::{DEFAULT_MIN_CONTACT_SEPARATION, GraspProblem, MotionModel};
use crate::solver::{ForceClosureSolver, SolverOptions, SolverReuse};
use crate::virtual_frame::VirtualFrame;

/// |n̂ · z_v| above which a contact normal counts as out of the plane of motion: sin 30°.
pub const PLANAR_MAX_OUT_OF_PLANE_COS: f64 = 0.5;

/// Which wrench balance the planner solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelChoice {
    /// Always planar (the paper's Eq. 15).
    Planar,
    /// Always spatial (6-D wrench).
    Spatial,
    /// Planar for up to 3 contacts (the paper's thumb-index-middle grasps), spatial for 4 or
    /// more (the four-finger variant of issue 5), and spatial whenever a contact normal lies
    /// more than 30° out of the fitted plane of motion (see [`PLANAR_MAX_OUT_OF_PLANE_COS`]).
    Auto,
}

impl ModelChoice {
    /// The motion model used for `n` contacts.
    pub fn for_contacts(self, n: usize) -> MotionModel {
        match self {
            Self::Planar => MotionModel::Planar,
            Self::Spatial => MotionModel::Spatial,
            Self::Auto if n <= 3 => MotionModel::Planar,
            Self::Auto => MotionModel::Spatial,
        }
    }
}

/// Settings of a [`GraspPlanner`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerConfig {
    /// μ = μ_n − tan(ε_nm).
    pub friction: Friction,
    /// Friction-cone linearisation.
    pub pyramid: FrictionPyramid,
    /// K_x of Eq. 16/17.
    pub stiffness: Stiffness,
    /// Planar, spatial or by contact count.
    pub model: ModelChoice,
    /// Normal of the plane of motion (hand frame) for planar problems; `None` fits it to the
    /// contacts (needs 3 non-collinear contacts).
    pub plane_normal: Option<Vector3<f64>>,
    /// δ of Eq. 17 (s), > 0.
    pub delta: f64,
    /// Distance below which two contacts are rejected as coincident (m).
    pub min_contact_separation: f64,
    /// LP options; the planner forces [`SolverReuse::InPlace`].
    pub solver: SolverOptions,
}

impl PlannerConfig {
    /// Defaults around the given friction and stiffness: 4-facet pyramid, [`ModelChoice::Auto`],
    /// fitted plane, δ = 1/60 s (one tactile period), default separation and LP options.
    pub fn new(friction: Friction, stiffness: Stiffness) -> Self {
        Self {
            friction,
            pyramid: FrictionPyramid::default(),
            stiffness,
            model: ModelChoice::Auto,
            plane_normal: None,
            delta: 1.0 / 60.0,
            min_contact_separation: DEFAULT_MIN_CONTACT_SEPARATION,
            solver: SolverOptions::default(),
        }
    }
}

/// One observed contact, hand frame: point, normal toward the object and, when the sensor
/// gives them, the tangents (t̂, ô). Without tangents the frame is completed: in the plane of
/// motion for planar problems ([`ContactFrame::from_normal_in_plane`]), from the hand axes for
/// spatial ones ([`ContactFrame::from_normal`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactObservation {
    /// Contact point x⁽¹⁾ (m).
    pub position: Vector3<f64>,
    /// n̂, toward the object (normalised here when tangents are absent).
    pub normal: Vector3<f64>,
    /// (t̂, ô), validated as a right-handed orthonormal frame with n̂ when present.
    pub tangents: Option<(Vector3<f64>, Vector3<f64>)>,
}

/// ζ̇_o^d of Eq. 17.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DesiredObjectVelocity {
    /// No motion: Eq. 16.
    Hold,
    /// A twist about the centre of mass in hand-frame axes; the planner expresses it in the
    /// virtual frame (planar: [v·x_v, v·y_v, ω·z_v]).
    Hand {
        /// Linear velocity (m/s).
        linear: Vector3<f64>,
        /// Angular velocity (rad/s).
        angular: Vector3<f64>,
    },
    /// A twist already in virtual-frame axes (as Eq. 17 states it).
    Virtual(ObjectTwist),
}

/// ω̂ of a hand-frame desired twist that turns the object; `None` for no rotation.
fn rotation_axis(velocity: &DesiredObjectVelocity) -> Option<Vector3<f64>> {
    match velocity {
        DesiredObjectVelocity::Hand { angular, .. } => angular.try_normalize(1e-9),
        _ => None,
    }
}

/// Per-contact result, in input order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPlan {
    /// The contact frame used (hand frame).
    pub contact: ContactFrame,
    /// x⁽¹⁾: the contact position.
    pub x1: Vector3<f64>,
    /// x⁽²⁾: Eq. 16, or Eq. 17 when a desired object velocity was given.
    pub x2: Vector3<f64>,
    /// λ_i in the contact frame [f_n, f_t, f_o].
    pub lambda: Vector3<f64>,
}

/// Everything one re-solve produced.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOutput {
    /// Conclusion of the LP (force closure, no force closure with contacts, solver failure).
    pub outcome: GraspOutcome,
    /// Filled only for force closure.
    pub contacts: Vec<ContactPlan>,
    /// Planar or spatial, as solved.
    pub motion: MotionModel,
    /// Whether Eq. 17 (true) or Eq. 16 (false) gave x⁽²⁾.
    pub manipulation: bool,
    /// G of the LP solved.
    pub grasp_matrix: DMatrix<f64>,
    /// F of the LP solved.
    pub friction_matrix: DMatrix<f64>,
    /// Whether clarabel was updated in place (same problem shape as the previous solve).
    pub reused_solver: bool,
    /// The LP's own setup and solve time (inside `elapsed`).
    pub lp_timing: SolveTiming,
    /// Interior-point iterations of the LP.
    pub iterations: u32,
    /// Wall time of the whole re-solve: frames, problem build, LP, attractors.
    pub elapsed: Duration,
}

/// The service's steady-state re-solve: one [`ForceClosureSolver`] in
/// [`SolverReuse::InPlace`] mode, updated while the contact set keeps its shape.
pub struct GraspPlanner {
    config: PlannerConfig,
    solver: ForceClosureSolver,
    frames: Vec<ContactFrame>,
    positions: Vec<Vector3<f64>>,
    output: PlanOutput,
}

impl GraspPlanner {
    /// A planner; validates δ, the separation and the plane normal.
    pub fn new(mut config: PlannerConfig) -> Result<Self, GraspError> {
        check_positive(config.delta, "time step delta")?;
        check_positive(config.min_contact_separation, "minimum contact separation")?;
        if let Some(n) = config.plane_normal {
            check_finite(n.as_slice(), || "plane normal".into())?;
            if n.norm() < 1e-12 {
                return Err(GraspError::ZeroVector {
                    what: "plane normal".into(),
                });
            }
        }
        config.solver.reuse = SolverReuse::InPlace;
        let solver = ForceClosureSolver::new(config.solver)?;
        Ok(Self {
            config,
            solver,
            frames: Vec::with_capacity(crate::MAX_CONTACTS),
            positions: Vec::with_capacity(crate::MAX_CONTACTS),
            output: PlanOutput {
                outcome: GraspOutcome::NoForceClosure {
                    reason: crate::NoForceClosureReason::ZeroMargin { eta: 0.0 },
                    contacts: Vec::new(),
                },
                contacts: Vec::with_capacity(crate::MAX_CONTACTS),
                motion: MotionModel::Planar,
                manipulation: false,
                grasp_matrix: DMatrix::zeros(0, 0),
                friction_matrix: DMatrix::zeros(0, 0),
                reused_solver: false,
                lp_timing: SolveTiming::default(),
                iterations: 0,
                elapsed: Duration::ZERO,
            },
        })
    }

    /// The settings in use.
    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// Build the problem for `observations` (hand frame) about `com`, solve Eq. 15 in place and
    /// derive x⁽²⁾ (Eq. 16, or Eq. 17 with `velocity`). Malformed input is an `Err`; a grasp
    /// that is not force closure is an `Ok` whose outcome says so (and has no contacts).
    pub fn plan(
        &mut self,
        observations: &[ContactObservation],
        com: &Vector3<f64>,
        velocity: &DesiredObjectVelocity,
    ) -> Result<&PlanOutput, GraspError> {
        let t0 = Instant::now();
        let n = observations.len();
        if n < 2 {
            return Err(GraspError::TooFewContacts { got: n });
        }
        if n > crate::MAX_CONTACTS {
            return Err(GraspError::TooManyContacts {
                got: n,
                max: crate::MAX_CONTACTS,
            });
        }
        let mut motion = self.config.model.for_contacts(n);
        self.positions.clear();
        self.positions
            .extend(observations.iter().map(|o| o.position));
        // Coincident contacts first: they would otherwise surface as an undetermined plane.
        let min = self.config.min_contact_separation;
        for a in 0..n {
            for b in a + 1..n {
                let distance = (self.positions[a] - self.positions[b]).norm();
                if distance < min {
                    return Err(GraspError::CoincidentContacts {
                        a,
                        b,
                        distance,
                        min_separation: min,
                    });
                }
            }
        }
        let mut plane = match (motion, self.config.plane_normal) {
            (MotionModel::Planar, Some(normal)) => Some(normal),
            (MotionModel::Planar, None) => {
                let vf = VirtualFrame::from_contacts(&self.positions)?;
                if vf.has_plane() {
                    Some(vf.plane_normal())
                } else {
                    // Two contacts (or collinear ones) fix no plane; a rotation does: the
                    // object turns in the plane normal to ω̂ (a pinch rolling it about ω̂).
                    Some(rotation_axis(velocity).ok_or(GraspError::PlaneUndetermined)?)
                }
            }
            (MotionModel::Spatial, _) => None,
        };
        // The planar model balances in-plane forces only: a contact normal far out of the
        // plane would contribute next to nothing to G λ while its friction cone still counts,
        // and the LP would report force closure for, e.g., three fingertips side by side all
        // pressing the same face (their plane fitted through nearly collinear points).
        if let Some(z) = plane {
            let worst = observations
                .iter()
                .enumerate()
                .map(|(i, o)| (i, (o.normal.dot(&z) / o.normal.norm()).abs()))
                .max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((contact, c)) = worst.filter(|(_, c)| *c > PLANAR_MAX_OUT_OF_PLANE_COS) {
                if self.config.model == ModelChoice::Auto {
                    motion = MotionModel::Spatial;
                    plane = None;
                } else {
                    return Err(GraspError::NormalOutOfPlane {
                        contact,
                        degrees: c.clamp(-1.0, 1.0).asin().to_degrees(),
                        max_degrees: PLANAR_MAX_OUT_OF_PLANE_COS.asin().to_degrees(),
                    });
                }
            }
        }
        self.frames.clear();
        for o in observations {
            let frame = match (o.tangents, plane) {
                (Some((t, b)), _) => ContactFrame::new(o.position, o.normal, t, b)?,
                (None, Some(z)) => ContactFrame::from_normal_in_plane(o.position, o.normal, z)?,
                (None, None) => ContactFrame::from_normal(o.position, o.normal)?,
            };
            self.frames.push(frame);
        }
        let builder = match (motion, plane) {
            (MotionModel::Planar, Some(z)) => {
                GraspProblem::planar(self.frames.clone(), *com, self.config.friction)
                    .plane_normal(z)
            }
            _ => GraspProblem::spatial(self.frames.clone(), *com, self.config.friction),
        };
        let problem = builder
            .pyramid(self.config.pyramid)
            .min_contact_separation(self.config.min_contact_separation)
            .build()?;
        let twist = self.virtual_twist(&problem, velocity)?;

        let sol = self.solver.solve(&problem)?;
        let out = &mut self.output;
        out.motion = motion;
        out.manipulation = twist.is_some();
        out.reused_solver = sol.reused_solver;
        out.lp_timing = sol.timing;
        out.iterations = sol.iterations;
        out.grasp_matrix.clone_from(&sol.grasp_matrix);
        out.friction_matrix.clone_from(&sol.friction_matrix);
        out.outcome.clone_from(&sol.outcome);
        out.contacts.clear();
        if let GraspOutcome::ForceClosure { lambda, .. } = &sol.outcome {
            for (i, (c, l)) in problem.contacts().iter().zip(lambda).enumerate() {
                let x2 = match &twist {
                    Some(tw) => manipulation_attractor(
                        &problem,
                        i,
                        l,
                        &self.config.stiffness,
                        tw,
                        self.config.delta,
                    )?,
                    None => grasp_attractor(c, l, &self.config.stiffness)?,
                };
                out.contacts.push(ContactPlan {
                    contact: *c,
                    x1: c.position(),
                    x2,
                    lambda: *l,
                });
            }
        }
        out.elapsed = t0.elapsed();
        Ok(&self.output)
    }

    /// ζ̇_o^d in virtual-frame axes, `None` for Eq. 16.
    fn virtual_twist(
        &self,
        problem: &GraspProblem,
        velocity: &DesiredObjectVelocity,
    ) -> Result<Option<ObjectTwist>, GraspError> {
        match *velocity {
            DesiredObjectVelocity::Hold => Ok(None),
            DesiredObjectVelocity::Virtual(tw) => Ok(Some(tw)),
            DesiredObjectVelocity::Hand { linear, angular } => {
                check_finite(linear.as_slice(), || "object linear velocity".into())?;
                check_finite(angular.as_slice(), || "object angular velocity".into())?;
                let rv_t = problem.virtual_frame().rotation().transpose();
                let (v, w) = (rv_t * linear, rv_t * angular);
                Ok(Some(match problem.motion() {
                    MotionModel::Planar => ObjectTwist::Planar(Vector3::new(v.x, v.y, w.z)),
                    MotionModel::Spatial => ObjectTwist::Spatial {
                        linear: v,
                        angular: w,
                    },
                }))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(n: usize, r: f64) -> Vec<ContactObservation> {
        (0..n)
            .map(|i| {
                let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                let p = Vector3::new(a.cos(), a.sin(), 0.0) * r;
                ContactObservation {
                    position: p,
                    normal: -p,
                    tangents: None,
                }
            })
            .collect()
    }

    fn planner() -> GraspPlanner {
        GraspPlanner::new(PlannerConfig::new(
            Friction::exact(0.5).unwrap(),
            Stiffness::isotropic(100.0).unwrap(),
        ))
        .unwrap()
    }

    #[test]
    fn ring_plans_push_along_the_normals_and_reuse_the_solver() {
        let mut p = planner();
        let com = Vector3::zeros();
        let first = p
            .plan(&ring(3, 0.04), &com, &DesiredObjectVelocity::Hold)
            .unwrap();
        assert!(first.outcome.is_force_closure());
        assert!(!first.reused_solver);
        assert_eq!(first.motion, MotionModel::Planar);
        for c in &first.contacts {
            // λ ≈ [1, 0, 0] and K_x = 100: x2 = x1 + n̂ / 100
            assert!((c.x2 - c.x1 - c.contact.normal() * 0.01).norm() < 1e-5);
        }
        let again = p
            .plan(&ring(3, 0.041), &com, &DesiredObjectVelocity::Hold)
            .unwrap();
        assert!(again.reused_solver);
        let four = p
            .plan(&ring(4, 0.04), &com, &DesiredObjectVelocity::Hold)
            .unwrap();
        assert_eq!(four.motion, MotionModel::Spatial);
        assert!(four.outcome.is_force_closure());
        assert!(!four.reused_solver);
    }

    /// Three fingertips side by side on one face, all pressing the same way (what the
    /// simulated hand did with the cuboid's end face): their plane, fitted through nearly
    /// collinear points, holds none of the normals. Auto falls back to the spatial model,
    /// which finds no force closure; an explicit planar model refuses the problem.
    fn side_by_side() -> Vec<ContactObservation> {
        [
            (0.040, -0.046, 0.060),
            (0.0405, 0.0, 0.0603),
            (0.040, 0.046, 0.060),
        ]
        .iter()
        .map(|&(x, y, z)| ContactObservation {
            position: Vector3::new(x, y, z),
            normal: -Vector3::z(),
            tangents: None,
        })
        .collect()
    }

    #[test]
    fn normals_out_of_the_fitted_plane_are_not_solved_as_planar() {
        let com = Vector3::new(0.04, 0.0, 0.035);
        let mut auto = planner();
        let out = auto
            .plan(&side_by_side(), &com, &DesiredObjectVelocity::Hold)
            .unwrap();
        assert_eq!(out.motion, MotionModel::Spatial);
        assert!(!out.outcome.is_force_closure(), "{:?}", out.outcome);
        let mut config = PlannerConfig::new(
            Friction::exact(0.5).unwrap(),
            Stiffness::isotropic(100.0).unwrap(),
        );
        config.model = ModelChoice::Planar;
        let mut planar = GraspPlanner::new(config).unwrap();
        match planar.plan(&side_by_side(), &com, &DesiredObjectVelocity::Hold) {
            Err(GraspError::NormalOutOfPlane { degrees, .. }) => assert!(degrees > 30.0),
            other => panic!("expected NormalOutOfPlane, got {other:?}"),
        }
    }

    /// A thumb–index pinch: two opposed contacts on the z axis.
    fn pinch() -> Vec<ContactObservation> {
        [1.0, -1.0]
            .map(|s| ContactObservation {
                position: Vector3::new(0.0, 0.0, s * 0.025),
                normal: Vector3::new(0.0, 0.0, -s),
                tangents: None,
            })
            .to_vec()
    }

    #[test]
    fn a_pinch_is_planned_in_the_plane_its_rotation_turns_it_in() {
        let mut p = planner();
        let com = Vector3::zeros();
        assert_eq!(
            p.plan(&pinch(), &com, &DesiredObjectVelocity::Hold)
                .unwrap_err(),
            GraspError::PlaneUndetermined,
            "holding fixes no plane"
        );
        let roll = DesiredObjectVelocity::Hand {
            linear: Vector3::zeros(),
            angular: Vector3::new(0.0, -0.3, 0.0),
        };
        let delta = p.config.delta;
        let out = p.plan(&pinch(), &com, &roll).unwrap();
        assert_eq!(out.motion, MotionModel::Planar);
        assert!(out.outcome.is_force_closure(), "{:?}", out.outcome);
        // Eq. 17: each attractor leads its contact by (ω × r) δ, in the x–z plane.
        for c in &out.contacts {
            let lead = Vector3::new(0.0, -0.3, 0.0).cross(&c.x1) * delta;
            let moved = c.x2 - c.x1 - c.contact.normal() * (c.x2 - c.x1).dot(&c.contact.normal());
            assert!((moved - lead).norm() < 1e-6, "{moved:?} vs {lead:?}");
        }
    }

    #[test]
    fn hand_frame_velocity_moves_the_attractors_by_v_delta() {
        let mut p = planner();
        let com = Vector3::zeros();
        let v = Vector3::new(0.01, -0.02, 0.0);
        let hold = p
            .plan(&ring(3, 0.04), &com, &DesiredObjectVelocity::Hold)
            .unwrap()
            .clone();
        let moved = p
            .plan(
                &ring(3, 0.04),
                &com,
                &DesiredObjectVelocity::Hand {
                    linear: v,
                    angular: Vector3::zeros(),
                },
            )
            .unwrap();
        assert!(moved.manipulation && !hold.manipulation);
        for (a, b) in hold.contacts.iter().zip(&moved.contacts) {
            assert!((b.x2 - a.x2 - v / 60.0).norm() < 1e-9);
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut p = planner();
        let com = Vector3::zeros();
        let h = DesiredObjectVelocity::Hold;
        assert_eq!(
            p.plan(&ring(1, 0.04), &com, &h).unwrap_err(),
            GraspError::TooFewContacts { got: 1 }
        );
        // two contacts: planar needs the plane given
        assert_eq!(
            p.plan(&ring(2, 0.04), &com, &h).unwrap_err(),
            GraspError::PlaneUndetermined
        );
        let mut nan = ring(3, 0.04);
        nan[1].normal.y = f64::NAN;
        assert!(matches!(
            p.plan(&nan, &com, &h),
            Err(GraspError::NonFinite { .. })
        ));
        let mut bad_frame = ring(3, 0.04);
        bad_frame[0].tangents = Some((Vector3::z(), Vector3::y()));
        assert!(p.plan(&bad_frame, &com, &h).is_err());
        let mut cfg = *p.config();
        cfg.delta = 0.0;
        assert!(GraspPlanner::new(cfg).is_err());
    }
}
