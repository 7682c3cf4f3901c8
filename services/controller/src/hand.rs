//! The hand-level controller: Algorithm 1 for all fingers, one `step` per control cycle.

use crate::coordination::coupled_ds::{Coordination, CoupledDs, FingerRole};
use crate::coordination::sequence::{AttractorSequence, ConvergenceTolerance};
use crate::error::{ControllerError, ensure_finite, ensure_positive};
use crate::finger::{FingerController, FingerInput};
use crate::kinematics::FingerKinematics;
use crate::regulation::RegulationStatus;
use crate::telemetry::HandTelemetry;
use crate::types::{
    FINGERS, FingerJacobian, HAND_JOINTS, JOINTS_PER_FINGER as NJ, JointLimits, JointVector,
    TaskVector,
};

/// Gravity compensation hook: joint torques that cancel gravity for finger `finger` at q.
pub trait GravityCompensation {
    /// τ_g(q) of one finger.
    fn torque(&self, finger: usize, q: &JointVector) -> JointVector;
}

/// No gravity compensation.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoGravity;

impl GravityCompensation for NoGravity {
    fn torque(&self, _finger: usize, _q: &JointVector) -> JointVector {
        JointVector::zeros()
    }
}

/// Hand-level settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandConfig {
    /// |τⱼ| limits, N·m (Allegro vendor figure ≈ 0.7 N·m).
    pub torque_limit: [f64; HAND_JOINTS],
    /// Joint damping of the safe-stop law τ = −c q̇, N·m·s/rad.
    pub safe_stop_damping: f64,
    /// When a segment of the plan counts as reached.
    pub tolerance: ConvergenceTolerance,
}

impl Default for HandConfig {
    fn default() -> Self {
        Self {
            torque_limit: [0.7; HAND_JOINTS],
            safe_stop_damping: 0.05,
            tolerance: ConvergenceTolerance::default(),
        }
    }
}

/// What one `step` did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepReport {
    /// Joints whose torque was clamped to its limit.
    pub saturated_joints: u16,
    /// Whether the plan moved to its next segment after this step.
    pub advanced_segment: bool,
    /// Whether the current segment is converged.
    pub converged: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Idle,
    Running,
}

/// Algorithm 1 for the four fingers of the hand, with kinematics `K`, low-level finger
/// controllers `C` (adaptive or Passive-DS) and gravity hook `G`. Lifecycle:
/// `new` → `set_plan` → `start` → `step`… → `stop`.
pub struct HandController<K, C, G = NoGravity> {
    kinematics: [K; FINGERS],
    limits: [JointLimits; FINGERS],
    fingers: [C; FINGERS],
    coupled: CoupledDs<FINGERS>,
    plan: Option<AttractorSequence<FINGERS>>,
    gravity: G,
    config: HandConfig,
    coordination: Coordination<FINGERS>,
    telemetry: HandTelemetry,
    phase: Phase,
}

impl<K: FingerKinematics, C: FingerController, G: GravityCompensation> HandController<K, C, G> {
    /// A controller; validates the configuration and the kinematics' joint limits.
    pub fn new(
        kinematics: [K; FINGERS],
        fingers: [C; FINGERS],
        coupled: CoupledDs<FINGERS>,
        gravity: G,
        config: HandConfig,
    ) -> Result<Self, ControllerError> {
        for &t in &config.torque_limit {
            ensure_positive(t, "torque_limit")?;
        }
        ensure_positive(config.safe_stop_damping, "safe_stop_damping")?;
        ensure_positive(config.tolerance.alpha, "tolerance.alpha")?;
        ensure_positive(config.tolerance.position, "tolerance.position")?;
        let mut limits = [[(0.0, 0.0); NJ]; FINGERS];
        for (l, k) in limits.iter_mut().zip(&kinematics) {
            *l = k.joint_limits();
            for &(lo, hi) in l.iter() {
                ensure_finite(&[lo, hi], "joint limits")?;
                if lo >= hi {
                    return Err(ControllerError::InvalidParameter {
                        name: "joint limits",
                        reason: "min must be below max",
                    });
                }
            }
        }
        Ok(Self {
            kinematics,
            limits,
            fingers,
            coupled,
            plan: None,
            gravity,
            config,
            coordination: Coordination::default(),
            telemetry: HandTelemetry::default(),
            phase: Phase::Idle,
        })
    }

    /// Sets the attractor plan (allocation happens here, never in `step`).
    pub fn set_plan(&mut self, plan: AttractorSequence<FINGERS>) {
        self.plan = Some(plan);
    }

    /// The plan.
    pub fn plan(&self) -> Option<&AttractorSequence<FINGERS>> {
        self.plan.as_ref()
    }

    /// The plan, mutable (e.g. [`AttractorSequence::assign`] in place, no allocation).
    pub fn plan_mut(&mut self) -> Option<&mut AttractorSequence<FINGERS>> {
        self.plan.as_mut()
    }

    /// The hand-level settings.
    pub fn config(&self) -> &HandConfig {
        &self.config
    }

    /// Sets the fingers' roles (coupled / independent / inactive).
    pub fn set_roles(&mut self, roles: [FingerRole; FINGERS]) {
        self.coupled.set_roles(roles);
    }

    /// The finger controllers (e.g. to save adaptive gains after a trial).
    pub fn fingers(&self) -> &[C; FINGERS] {
        &self.fingers
    }

    /// Mutable finger controllers (e.g. to load gains before a trial).
    pub fn fingers_mut(&mut self) -> &mut [C; FINGERS] {
        &mut self.fingers
    }

    /// The kinematics.
    pub fn kinematics(&self) -> &[K; FINGERS] {
        &self.kinematics
    }

    /// The last cycle's telemetry (no allocation; copy it out if needed).
    pub fn telemetry(&self) -> &HandTelemetry {
        &self.telemetry
    }

    /// The last cycle's coordination result.
    pub fn coordination(&self) -> &Coordination<FINGERS> {
        &self.coordination
    }

    /// Whether `start` has been called and `stop` has not.
    pub fn is_running(&self) -> bool {
        self.phase == Phase::Running
    }

    /// Starts a trial from the measured joint state (reference models start there).
    pub fn start(
        &mut self,
        q: &[f64; HAND_JOINTS],
        qd: &[f64; HAND_JOINTS],
    ) -> Result<(), ControllerError> {
        ensure_finite(q, "joint positions")?;
        ensure_finite(qd, "joint velocities")?;
        if self.plan.is_none() {
            return Err(ControllerError::Lifecycle(
                "start without an attractor plan",
            ));
        }
        for i in 0..FINGERS {
            let (qi, qdi) = finger_slices(q, qd, i);
            self.fingers[i].start(&qi, &qdi);
        }
        self.telemetry = HandTelemetry::default();
        self.phase = Phase::Running;
        Ok(())
    }

    /// Ends the trial; `step` is refused until the next `start`.
    pub fn stop(&mut self) {
        self.phase = Phase::Idle;
    }

    /// One control cycle (Algorithm 1 steps 1–10 for every finger): reads q, q̇ of the 16
    /// joints and the period `dt` (also Remark 1's δ in step 5), writes 16 clamped torques
    /// into `tau`. Allocates nothing (the clarabel QP paths: see tests/no_alloc.rs).
    /// On invalid input, `tau` receives the safe-stop torques (when q̇ is finite) or zeros.
    pub fn step(
        &mut self,
        q: &[f64; HAND_JOINTS],
        qd: &[f64; HAND_JOINTS],
        dt: f64,
        tau: &mut [f64; HAND_JOINTS],
    ) -> Result<StepReport, ControllerError> {
        if let Err(e) = Self::check_inputs(q, qd, dt) {
            self.safe_stop(qd, tau);
            return Err(e);
        }
        if self.phase != Phase::Running {
            self.safe_stop(qd, tau);
            return Err(ControllerError::Lifecycle("step before start"));
        }
        let Some(plan) = self.plan.as_mut() else {
            self.safe_stop(qd, tau);
            return Err(ControllerError::Lifecycle("no attractor plan"));
        };
        // Step 1: feedback.
        let mut x = [TaskVector::zeros(); FINGERS];
        let mut jac = [FingerJacobian::zeros(); FINGERS];
        let mut qs = [JointVector::zeros(); FINGERS];
        let mut qds = [JointVector::zeros(); FINGERS];
        for i in 0..FINGERS {
            (qs[i], qds[i]) = finger_slices(q, qd, i);
            x[i] = self.kinematics[i].position(&qs[i]);
            jac[i] = self.kinematics[i].jacobian(&qs[i]);
        }
        // Steps 2–6.
        let z_d = plan.z_desired();
        self.coupled
            .step(plan.pairs(), z_d, &x, dt, &mut self.coordination);
        // Steps 7–10 per finger, then gravity hook and clamping.
        let roles = *self.coupled.roles();
        let mut saturated = 0u16;
        let mut finite = true;
        for i in 0..FINGERS {
            let t = if roles[i] == FingerRole::Inactive {
                -qds[i] * self.config.safe_stop_damping
            } else {
                let torque_limit =
                    JointVector::from_fn(|j, _| self.config.torque_limit[i * NJ + j]);
                let input = FingerInput {
                    q: &qs[i],
                    qd: &qds[i],
                    x: &x[i],
                    jacobian: &jac[i],
                    x_dot_desired: &self.coordination.fingers[i].x_dot_desired,
                    joint_limits: &self.limits[i],
                    torque_limit: &torque_limit,
                    dt,
                };
                let mut t = self.fingers[i].torque(&input);
                if self.fingers[i].wants_gravity_compensation() {
                    t += self.gravity.torque(i, &qs[i]);
                }
                t
            };
            for j in 0..NJ {
                let k = i * NJ + j;
                let lim = self.config.torque_limit[k];
                let v = t[j];
                if !v.is_finite() {
                    finite = false;
                }
                let c = v.clamp(-lim, lim);
                if c != v {
                    saturated += 1;
                }
                tau[k] = c;
            }
        }
        if !finite {
            self.safe_stop(qd, tau);
            return Err(ControllerError::NonFinite("computed torque"));
        }
        // Convergence of the segment, then advance the plan.
        let tol = self.config.tolerance;
        let mut converged = true;
        for i in 0..FINGERS {
            if roles[i] == FingerRole::Inactive {
                continue;
            }
            let fc = &self.coordination.fingers[i];
            if (fc.alpha - z_d).abs() >= tol.alpha || (x[i] - fc.x_desired).norm() >= tol.position {
                converged = false;
            }
        }
        let segment = plan.segment_index();
        let advanced = plan.advance_if(converged);
        self.record(&x, segment, saturated);
        Ok(StepReport {
            saturated_joints: saturated,
            advanced_segment: advanced,
            converged,
        })
    }

    /// The safe stop without a measurement to justify any torque: τ = 0 for every joint. The
    /// loop's watchdog uses it when the joint state went stale (a q̇ that old says nothing
    /// about how the joints move now: damping it would be a constant torque, not damping).
    pub fn safe_stop_zero(&mut self, tau: &mut [f64; HAND_JOINTS]) {
        *tau = [0.0; HAND_JOINTS];
        self.telemetry.safe_stop = true;
    }

    /// The damping-only safe-stop law τ = −c q̇ (clamped) from a FRESH q̇ (the state this cycle
    /// was given); non-finite q̇ gives zero torque. For a stale state: [`Self::safe_stop_zero`].
    pub fn safe_stop(&mut self, qd: &[f64; HAND_JOINTS], tau: &mut [f64; HAND_JOINTS]) {
        for k in 0..HAND_JOINTS {
            let lim = self.config.torque_limit[k];
            let v = -self.config.safe_stop_damping * qd[k];
            tau[k] = if v.is_finite() {
                v.clamp(-lim, lim)
            } else {
                0.0
            };
        }
        self.telemetry.safe_stop = true;
    }

    fn check_inputs(
        q: &[f64; HAND_JOINTS],
        qd: &[f64; HAND_JOINTS],
        dt: f64,
    ) -> Result<(), ControllerError> {
        ensure_finite(q, "joint positions")?;
        ensure_finite(qd, "joint velocities")?;
        ensure_positive(dt, "dt")
    }

    fn record(&mut self, x: &[TaskVector; FINGERS], segment: usize, saturated: u16) {
        let t = &mut self.telemetry;
        t.cycle += 1;
        t.safe_stop = false;
        t.segment = segment;
        t.saturated_joints = saturated;
        t.z_coupling = self.coordination.z_coupling;
        for (i, xi) in x.iter().enumerate() {
            let fc = &self.coordination.fingers[i];
            let ft = self.fingers[i].telemetry();
            t.alpha[i] = fc.alpha;
            t.z[i] = fc.z;
            t.x[i] = [xi[0], xi[1], xi[2]];
            t.x_dot_desired[i] = [
                fc.x_dot_desired[0],
                fc.x_dot_desired[1],
                fc.x_dot_desired[2],
            ];
            t.task_error[i] = (xi - fc.x_desired).norm();
            t.joint_tracking_error[i] = ft.tracking_error;
            t.stiffness[i] = [
                ft.stiffness[0],
                ft.stiffness[1],
                ft.stiffness[2],
                ft.stiffness[3],
            ];
            t.regulation[i] = ft.regulation;
            t.box_projections[i] = ft.box_projections;
            t.windup_freezes[i] = ft.windup_freezes;
        }
    }
}

fn finger_slices(
    q: &[f64; HAND_JOINTS],
    qd: &[f64; HAND_JOINTS],
    i: usize,
) -> (JointVector, JointVector) {
    (
        JointVector::from_column_slice(&q[i * NJ..(i + 1) * NJ]),
        JointVector::from_column_slice(&qd[i * NJ..(i + 1) * NJ]),
    )
}

impl Default for HandTelemetry {
    fn default() -> Self {
        Self {
            cycle: 0,
            safe_stop: false,
            segment: 0,
            saturated_joints: 0,
            z_coupling: 0.0,
            alpha: [0.0; FINGERS],
            z: [0.0; FINGERS],
            x: [[0.0; 3]; FINGERS],
            x_dot_desired: [[0.0; 3]; FINGERS],
            task_error: [0.0; FINGERS],
            joint_tracking_error: [0.0; FINGERS],
            stiffness: [[0.0; NJ]; FINGERS],
            box_projections: [0; FINGERS],
            windup_freezes: [0; FINGERS],
            regulation: [RegulationStatus::PseudoInverse; FINGERS],
        }
    }
}
