//! The per-finger low-level controller interface (Eq. 2: τᵢ = uᵢ(ẋᵢ^d, qᵢ, q̇ᵢ)) and its two
//! implementations: the paper's adaptive controller and the Passive-DS baseline.

use crate::error::ControllerError;
use crate::joint_control::adaptive_law::{AdaptationParams, AdaptiveGains, AdaptiveLaw};
use crate::joint_control::passive_ds::{PassiveDs, PassiveDsParams};
use crate::joint_control::reference_model::ReferenceModel;
use crate::regulation::pinv::DampedLeastSquares;
use crate::regulation::qp::{QpRegulation, QpWeights};
use crate::regulation::qp_condensed::CondensedQpRegulation;
use crate::regulation::{RegulationInput, RegulationOutput, RegulationStatus};
use crate::types::{FingerJacobian, JointLimits, JointState, JointVector, TaskVector, joint_state};

/// What a finger controller reads each cycle.
#[derive(Debug, Clone, Copy)]
pub struct FingerInput<'a> {
    /// Joint positions qᵢ.
    pub q: &'a JointVector,
    /// Joint velocities q̇ᵢ.
    pub qd: &'a JointVector,
    /// Fingertip position xᵢ.
    pub x: &'a TaskVector,
    /// J(qᵢ).
    pub jacobian: &'a FingerJacobian,
    /// ẋᵢ^d from the coupled DS (Eq. 9).
    pub x_dot_desired: &'a TaskVector,
    /// Joint limits.
    pub joint_limits: &'a JointLimits,
    /// |τⱼ| the joints can take, N·m (the hand clamps to it after this controller).
    pub torque_limit: &'a JointVector,
    /// Control period, s.
    pub dt: f64,
}

/// What a finger controller reports after a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FingerTelemetry {
    /// Joint stiffness κ (adaptive: ½(‖(Ψ_ζ)ⱼ‖ + ‖(Ψ_r)ⱼ‖); Passive-DS: 0, it has none).
    pub stiffness: JointVector,
    /// Joint-row updates the gain box clipped since start (adaptive only).
    pub box_projections: u64,
    /// Joint-row gradient steps the torque-limit anti-windup froze since start (adaptive only).
    pub windup_freezes: u64,
    /// ζ^d (adaptive) — zero for Passive-DS.
    pub zeta_desired: JointState,
    /// ‖ζ − ζ^d‖ (adaptive) or ‖ẋ − ẋ^d‖ (Passive-DS).
    pub tracking_error: f64,
    /// The IK path's status.
    pub regulation: RegulationStatus,
}

/// A low-level finger controller that an experiment can swap (Eq. 2).
#[doc(alias = "Eq. 2")]
pub trait FingerController {
    /// Called once at `start` with the measured state.
    fn start(&mut self, q: &JointVector, qd: &JointVector);
    /// Joint torques for this cycle (before gravity compensation and clamping).
    fn torque(&mut self, input: &FingerInput<'_>) -> JointVector;
    /// The last cycle's telemetry.
    fn telemetry(&self) -> FingerTelemetry;
    /// Whether the hand should add its gravity-compensation hook to this controller's torque.
    fn wants_gravity_compensation(&self) -> bool {
        false
    }
}

/// Which IK path produces r (Appendix B-A).
#[derive(Debug)]
pub enum IkPath {
    /// Damped-least-squares pseudo-inverse, then r = −B_r† A_r ζ^d.
    PseudoInverse(DampedLeastSquares),
    /// The QP of Eq. 23 as written (15 variables; boxed: the clarabel solver is large).
    Qp(Box<QpRegulation>),
    /// The same QP with its equality constraints eliminated (4 variables, same solution).
    CondensedQp(Box<CondensedQpRegulation>),
}

impl IkPath {
    /// The QP path for this model and weights, solver built once here.
    pub fn qp(
        model: &ReferenceModel,
        weights: QpWeights,
        dt: f64,
    ) -> Result<Self, ControllerError> {
        Ok(Self::Qp(Box::new(QpRegulation::new(model, weights, dt)?)))
    }

    /// The condensed QP path, solver built once here.
    pub fn condensed_qp(weights: QpWeights, dt: f64) -> Result<Self, ControllerError> {
        Ok(Self::CondensedQp(Box::new(CondensedQpRegulation::new(
            weights, dt,
        )?)))
    }

    fn solve(&mut self, model: &ReferenceModel, input: &RegulationInput<'_>) -> RegulationOutput {
        match self {
            IkPath::PseudoInverse(p) => p.solve(model, input),
            IkPath::Qp(q) => q.solve(model, input),
            IkPath::CondensedQp(q) => q.solve(model, input),
        }
    }
}

/// Algorithm 1 steps 7–10 for one finger: IK → r, ζ^d (Eq. 23 / App. B-A), ζ (step 8),
/// τ = Eq. 13 (step 9), Ψ update by Eq. 14 (step 10).
///
/// Step 8 prints ζ ← [q̇ᵀ, qᵀ]ᵀ while Section V-B defines ζ = [qᵀ, q̇ᵀ]ᵀ; the order only
/// permutes rows/columns of A_r, B_r, P and Ψ_ζ, and we use Section V-B's [q; q̇] throughout.
#[derive(Debug)]
pub struct AdaptiveFinger {
    law: AdaptiveLaw,
    ik: IkPath,
    last: RegulationOutput,
    tracking_error: f64,
}

impl AdaptiveFinger {
    /// An adaptive finger with this law and IK path.
    pub fn new(law: AdaptiveLaw, ik: IkPath) -> Self {
        Self {
            law,
            ik,
            last: RegulationOutput::default(),
            tracking_error: 0.0,
        }
    }

    /// Defaults everywhere (default reference model, Eq. 14 parameters, zero gains) with the
    /// given IK path.
    pub fn with_defaults(ik: IkPath) -> Result<Self, ControllerError> {
        let law = AdaptiveLaw::new(
            ReferenceModel::default(),
            AdaptationParams::default(),
            AdaptiveGains::default(),
        )?;
        Ok(Self::new(law, ik))
    }

    /// The adaptive law (gains, reference state).
    pub fn law(&self) -> &AdaptiveLaw {
        &self.law
    }

    /// Mutable access, e.g. to load the previous trial's gains.
    pub fn law_mut(&mut self) -> &mut AdaptiveLaw {
        &mut self.law
    }

    /// The IK path.
    pub fn ik(&self) -> &IkPath {
        &self.ik
    }

    /// The last regulation output (r, ζ^d, δ).
    pub fn last_regulation(&self) -> &RegulationOutput {
        &self.last
    }
}

impl FingerController for AdaptiveFinger {
    fn start(&mut self, q: &JointVector, qd: &JointVector) {
        self.law.reset(&joint_state(q, qd));
    }

    fn torque(&mut self, input: &FingerInput<'_>) -> JointVector {
        let reg_in = RegulationInput {
            q: input.q,
            jacobian: input.jacobian,
            x_dot_desired: input.x_dot_desired,
            joint_limits: input.joint_limits,
            dt: input.dt,
        };
        // Step 7.
        let reg = self.ik.solve(self.law.model(), &reg_in);
        // Step 8.
        let zeta = joint_state(input.q, input.qd);
        // Steps 9 and 10.
        let tau = self
            .law
            .control_and_update(&zeta, &reg.r, input.dt, input.torque_limit);
        self.tracking_error = (zeta - reg.zeta_desired).norm();
        self.last = reg;
        tau
    }

    fn telemetry(&self) -> FingerTelemetry {
        FingerTelemetry {
            stiffness: self.law.stiffness(),
            box_projections: self.law.telemetry().box_projections,
            windup_freezes: self.law.telemetry().windup_freezes,
            zeta_desired: self.last.zeta_desired,
            tracking_error: self.tracking_error,
            regulation: self.last.status,
        }
    }
}

/// The Passive-DS baseline for one finger: u = −D(x)(ẋ − f(x)) with ẋ = J q̇ and f(x) = ẋ^d,
/// τ = Jᵀ u (gravity compensation added by the hand's hook).
#[derive(Debug, Clone, Copy)]
pub struct PassiveDsFinger {
    law: PassiveDs,
    tracking_error: f64,
}

impl PassiveDsFinger {
    /// A Passive-DS finger with these gains.
    pub fn new(params: PassiveDsParams) -> Result<Self, ControllerError> {
        Ok(Self {
            law: PassiveDs::new(params)?,
            tracking_error: 0.0,
        })
    }

    /// The task-space law.
    pub fn law(&self) -> &PassiveDs {
        &self.law
    }
}

impl FingerController for PassiveDsFinger {
    fn start(&mut self, _q: &JointVector, _qd: &JointVector) {
        self.tracking_error = 0.0;
    }

    fn torque(&mut self, input: &FingerInput<'_>) -> JointVector {
        let x_dot = input.jacobian * input.qd;
        let u = self.law.force(&x_dot, input.x_dot_desired);
        self.tracking_error = (x_dot - input.x_dot_desired).norm();
        input.jacobian.transpose() * u
    }

    fn telemetry(&self) -> FingerTelemetry {
        FingerTelemetry {
            tracking_error: self.tracking_error,
            ..FingerTelemetry::default()
        }
    }

    fn wants_gravity_compensation(&self) -> bool {
        true
    }
}

/// Either controller, so an experiment can choose at run time with one type.
// Not boxed: the four controllers live in a fixed array for the whole trial and are never
// moved on the per-cycle path, so the size difference costs nothing but memory (~14 KB).
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum AnyFingerController {
    /// The paper's adaptive controller.
    Adaptive(AdaptiveFinger),
    /// The Passive-DS baseline.
    PassiveDs(PassiveDsFinger),
}

impl FingerController for AnyFingerController {
    fn start(&mut self, q: &JointVector, qd: &JointVector) {
        match self {
            Self::Adaptive(c) => c.start(q, qd),
            Self::PassiveDs(c) => c.start(q, qd),
        }
    }
    fn torque(&mut self, input: &FingerInput<'_>) -> JointVector {
        match self {
            Self::Adaptive(c) => c.torque(input),
            Self::PassiveDs(c) => c.torque(input),
        }
    }
    fn telemetry(&self) -> FingerTelemetry {
        match self {
            Self::Adaptive(c) => c.telemetry(),
            Self::PassiveDs(c) => c.telemetry(),
        }
    }
    fn wants_gravity_compensation(&self) -> bool {
        match self {
            Self::Adaptive(c) => c.wants_gravity_compensation(),
            Self::PassiveDs(c) => c.wants_gravity_compensation(),
        }
    }
}
