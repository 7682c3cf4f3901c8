//! Section V-C: control rule (Eq. 13) and adaptive laws (Eq. 14) of one finger (MRAC).

use nalgebra::{Matrix4, SMatrix};

use crate::error::{ControllerError, ensure_finite, ensure_positive};
use crate::joint_control::impedance_regulation::{AdaptationForm, Regulation};
use crate::joint_control::reference_model::ReferenceModel;
use crate::types::{JOINTS_PER_FINGER as NJ, JointState, JointVector, STATE_DIM as NS};

/// The paper's desired joint stiffness κ* (Section V-C), the same for every finger.
pub const PAPER_KAPPA_STAR: [f64; NJ] = [0.15, 0.12, 0.1, 0.05];
/// The paper's error tolerance εⱼ = 0.02 for every joint.
pub const PAPER_EPSILON: f64 = 0.02;
/// s₀ of the authors' activation S (fkhadivar/allegro_toolkit).
pub const AUTHORS_ACTIVATION_PEAK: f64 = 0.5;
/// e_max of the authors' error clip, their value: ‖e‖ above it adapts as if it were e_max, which
/// bounds how fast the gradient term moves the gains. A moving finger's e = ζ − ζ_r is mostly
/// its velocity part, and a smaller clip starved the approach from zero gains
/// (docs/notes/2026-12-17-authors-form-error-clip.md).
pub const AUTHORS_ERROR_CLIP: f64 = 0.5;
/// e_dz, the authors' dead zone: their errors below a tenth of their e_max adapt nothing, i.e.
/// ‖q − q^d‖ ≲ 0.01 rad; the same joint-position tolerance here.
pub const AUTHORS_DEAD_ZONE: f64 = 0.01;
/// Rows with a smaller norm have Υ = 0 in the authors' form.
const AUTHORS_NORM_FLOOR: f64 = 1e-3;

/// The adaptive gains Ψ_ζ (n_j × 2n_j) and Ψ_r (n_j × n_j) of Eq. 13.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveGains {
    /// Ψ_ζ, multiplying ζ = [q; q̇].
    pub psi_zeta: SMatrix<f64, NJ, NS>,
    /// Ψ_r, multiplying r.
    pub psi_r: Matrix4<f64>,
}

impl Default for AdaptiveGains {
    /// Zero gains, the paper's initial guess in Section VII-A1.
    fn default() -> Self {
        Self {
            psi_zeta: SMatrix::zeros(),
            psi_r: Matrix4::zeros(),
        }
    }
}

impl AdaptiveGains {
    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.psi_zeta
            .iter()
            .chain(self.psi_r.iter())
            .all(|v| v.is_finite())
    }
}

/// Parameters of Eq. 14.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AdaptationParams {
    /// Which reading of the regulation term (`--adaptation printed|authors`); see
    /// [`Regulation`](crate::Regulation) (`src/joint_control/impedance_regulation.rs`).
    #[serde(default)]
    pub form: AdaptationForm,
    /// Diagonal of Λ_ζ ≻ 0.
    pub lambda_zeta: [f64; NJ],
    /// Diagonal of Λ_r ≻ 0.
    pub lambda_r: [f64; NJ],
    /// κⱼ*, the desired stiffness in Υ.
    pub kappa_star: [f64; NJ],
    /// εⱼ, the error tolerance in S (0 switches the regulation off for joint j); the width of
    /// S's Gaussian in the authors' form.
    pub epsilon: [f64; NJ],
    /// σⱼ, the width of S's Gaussian in the printed form (not given in the paper).
    pub sigma: [f64; NJ],
    /// ι > 0 in the printed Υ (not given in the paper).
    pub iota: f64,
    /// s₀, the peak of S in the authors' form.
    pub activation_peak: f64,
    /// e_max: the authors' form clips ‖e‖ to it.
    pub error_clip: f64,
    /// e_dz, the authors' dead zone: ‖e‖ below it adapts nothing.
    pub dead_zone: f64,
    /// Box of the gains, |(Ψ_ζ)ⱼₖ| ≤ bound for the joint-position columns k < n_j, N·m/rad
    /// (`f64::INFINITY`: unbounded). See [`AdaptiveLaw`], "Gain bounds".
    pub bound_position: f64,
    /// |(Ψ_ζ)ⱼₖ| ≤ bound for the joint-velocity columns k ≥ n_j, N·m·s/rad.
    pub bound_velocity: f64,
    /// |(Ψ_r)ⱼₖ| ≤ bound, N·m/rad.
    pub bound_regulation: f64,
}

impl Default for AdaptationParams {
    fn default() -> Self {
        Self {
            form: AdaptationForm::Authors,
            // The paper gives no values ("the adaptation rate has to be faster than the actual
            // dynamics"); 1.0 reaches contact with all four fingers of the simulated hand in
            // ≈ 2 s from zero gains (services/controller/README.md). With B_rᵀP ≈ [0.5, 5] per
            // joint (default reference model) and r ≈ q ~ 1 rad, Λ = 1 moves a gain by ~0.1
            // per second per 0.1 rad of error.
            lambda_zeta: [1.0; NJ],
            lambda_r: [1.0; NJ],
            kappa_star: PAPER_KAPPA_STAR,
            epsilon: [PAPER_EPSILON; NJ],
            sigma: [PAPER_EPSILON; NJ],
            iota: 1.0,
            activation_peak: AUTHORS_ACTIVATION_PEAK,
            error_clip: AUTHORS_ERROR_CLIP,
            dead_zone: AUTHORS_DEAD_ZONE,
            // ≈ 13 κ*₁: far above any stiffness the paper asks for, below the ±0.7 N·m the
            // Allegro's joints give over 0.35 rad.
            bound_position: 2.0,
            // The sampled loop's limit (see "Gain bounds"): an explicit damping d with one
            // period of delay on a joint of inertia I is stable for d dt / I ≲ 1; the
            // simulated Allegro's lightest joints (armature 1e-4 kg·m² plus ≈ 0.5e-4 of link)
            // give d ≲ 0.15 N·m·s/rad at 1 kHz, and the four velocity gains of a row add up.
            bound_velocity: 0.1,
            bound_regulation: 2.0,
        }
    }
}

impl AdaptationParams {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), ControllerError> {
        for j in 0..NJ {
            ensure_positive(self.lambda_zeta[j], "lambda_zeta")?;
            ensure_positive(self.lambda_r[j], "lambda_r")?;
            ensure_positive(self.sigma[j], "sigma")?;
            ensure_finite(&[self.kappa_star[j], self.epsilon[j]], "kappa_star/epsilon")?;
            if self.kappa_star[j] < 0.0 || self.epsilon[j] < 0.0 {
                return Err(ControllerError::InvalidParameter {
                    name: "kappa_star/epsilon",
                    reason: "must be >= 0",
                });
            }
        }
        for (b, name) in [
            (self.bound_position, "bound_position"),
            (self.bound_velocity, "bound_velocity"),
            (self.bound_regulation, "bound_regulation"),
        ] {
            if b.is_nan() || b <= 0.0 {
                return Err(ControllerError::InvalidParameter {
                    name,
                    reason: "must be > 0 (infinity: unbounded)",
                });
            }
        }
        ensure_positive(self.activation_peak, "activation_peak")?;
        ensure_positive(self.error_clip, "error_clip")?;
        if !(0.0..self.error_clip).contains(&self.dead_zone) {
            return Err(ControllerError::InvalidParameter {
                name: "dead_zone",
                reason: "must be in [0, error_clip)",
            });
        }
        ensure_positive(self.iota, "iota")
    }

    /// The constants of the regulation term.
    pub fn regulation(&self) -> Regulation {
        Regulation {
            form: self.form,
            activation_peak: self.activation_peak,
            error_clip: self.error_clip,
            dead_zone: self.dead_zone,
            norm_floor: AUTHORS_NORM_FLOOR,
            iota: self.iota,
        }
    }

    /// Whether `gains` lie in the box of [`AdaptationParams::bound_position`] etc.
    pub fn bounds_hold(&self, gains: &AdaptiveGains) -> bool {
        let z = &gains.psi_zeta;
        (0..NJ).all(|j| {
            (0..NS).all(|k| z[(j, k)].abs() <= self.bound_of_zeta_column(k))
                && (0..NJ).all(|k| gains.psi_r[(j, k)].abs() <= self.bound_regulation)
        })
    }

    fn bound_of_zeta_column(&self, k: usize) -> f64 {
        if k < NJ {
            self.bound_position
        } else {
            self.bound_velocity
        }
    }
}

/// The state of the adaptation after a step, for telemetry.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AdaptationTelemetry {
    /// e = ζ − ζ_r (before the authors' clip and dead zone).
    pub error: JointState,
    /// Diagonal of S.
    pub activation: JointVector,
    /// Joint-row updates (one per joint per cycle) in which the gain box clipped an entry,
    /// since [`AdaptiveLaw::reset`].
    pub box_projections: u64,
    /// Joint-row updates whose gradient term the torque-limit anti-windup froze, since
    /// [`AdaptiveLaw::reset`].
    pub windup_freezes: u64,
}

/// MRAC of one finger: reference state ζ_r (Eq. 11), gains (Eq. 13), adaptation (Eq. 14).
///
/// # Eq. 14's regulation term
/// Two readings, chosen by [`AdaptationParams::form`] (`--adaptation printed|authors`): the
/// equation as printed and the first author's implementation, the default. Their S, Υ, the
/// error clip with its dead zone, and the authors' fixed point ‖Ψⱼ‖ → κⱼ* (with the bias
/// κⱼ* + |gⱼ|‖ξ‖/Sⱼⱼ a remaining gradient leaves) are derived in
/// `src/joint_control/impedance_regulation.rs` ([`Regulation`](crate::Regulation)).
///
/// # Choices where the paper is loose
/// * **e.** Section V-C and Appendix B-B write e = ζ − ζ^d, but the error dynamics Eq. 25
///   subtract Eq. 11 from Eq. 12, which needs e = ζ − ζ_r with ζ_r integrated by Eq. 11. We
///   adapt on e = ζ − ζ_r (standard MRAC; the authors' code uses ζ − ζ^d) and report ζ − ζ^d
///   separately.
/// * **Torque limits.** Eq. 14 assumes the plant receives ν. A real joint clamps it (the
///   Allegro's ≈ 0.7 N·m), and then e grows for a reason no gain can fix, so the gradient term
///   winds the gains up. [`AdaptiveLaw::update_limited`] freezes the gradient term of joint
///   j's rows while νⱼ is clamped *and* that term would push νⱼ further out (conditional
///   integration, the standard anti-windup of adaptive control, e.g. Lavretsky & Wise,
///   *Robust and Adaptive Control*, 2013, ch. 10); the regulation term −SΥΨ still acts.
/// * **Gain bounds.** Eq. 14 is a continuous-time law; run at 1 kHz with one period between
///   measurement and torque, a joint-velocity gain above ≈ I/dt makes the loop oscillate at
///   the sampling rate, and the gradient term then feeds on that oscillation (e q̇ᵀ keeps
///   growing the damping). Each Euler step is therefore followed by the projection onto a box
///   |Ψⱼₖ| ≤ bound ([`AdaptationParams::bound_position`], `bound_velocity`,
///   `bound_regulation`): the projection operator of robust adaptive control (Ioannou & Sun,
///   *Robust Adaptive Control*, §8.5), which keeps Theorem 4's Lyapunov argument whenever the
///   ideal gains lie inside the box. The authors clip at 50. How often the box and the
///   anti-windup act is counted in [`AdaptationTelemetry`].
/// * **Discretisation.** Eq. 14 by explicit Euler over dt, Eq. 11 by Heun's method.
/// * **κ readout.** κⱼ = ½ (‖(Ψ_ζ)ⱼ‖ + ‖(Ψ_r)ⱼ‖), the row norms the authors' Υ regulates (and
///   their `get_impedance`). The diagonal entry −(Ψ_ζ)ⱼⱼ is not the closed-loop stiffness:
///   with the pseudo-inverse r the q terms of Ψ_ζ and Ψ_r cancel at ideal matching.
#[derive(Debug, Clone, Copy, PartialEq)]
#[doc(alias("Eq. 13", "Eq. 14"))]
pub struct AdaptiveLaw {
    model: ReferenceModel,
    params: AdaptationParams,
    /// S, Υ and the error clip of `params`, built once.
    regulation: Regulation,
    gains: AdaptiveGains,
    zeta_r: JointState,
    telemetry: AdaptationTelemetry,
}

impl AdaptiveLaw {
    /// A law with this reference model, parameters and initial gains.
    pub fn new(
        model: ReferenceModel,
        params: AdaptationParams,
        gains: AdaptiveGains,
    ) -> Result<Self, ControllerError> {
        params.validate()?;
        if !gains.is_finite() {
            return Err(ControllerError::NonFinite("initial adaptive gains"));
        }
        if !params.bounds_hold(&gains) {
            return Err(ControllerError::InvalidParameter {
                name: "initial adaptive gains",
                reason: "outside the gain bounds",
            });
        }
        Ok(Self {
            model,
            params,
            regulation: params.regulation(),
            gains,
            zeta_r: JointState::zeros(),
            telemetry: AdaptationTelemetry::default(),
        })
    }

    /// The reference model.
    pub fn model(&self) -> &ReferenceModel {
        &self.model
    }
    /// Eq. 14's parameters.
    pub fn params(&self) -> &AdaptationParams {
        &self.params
    }
    /// Current Ψ_ζ, Ψ_r.
    pub fn gains(&self) -> &AdaptiveGains {
        &self.gains
    }
    /// Replaces the gains (e.g. with the previous trial's, Algorithm 1's initial guess).
    pub fn set_gains(&mut self, gains: AdaptiveGains) -> Result<(), ControllerError> {
        if !gains.is_finite() {
            return Err(ControllerError::NonFinite("adaptive gains"));
        }
        if !self.params.bounds_hold(&gains) {
            return Err(ControllerError::InvalidParameter {
                name: "adaptive gains",
                reason: "outside the gain bounds",
            });
        }
        self.gains = gains;
        Ok(())
    }
    /// ζ_r.
    pub fn reference_state(&self) -> &JointState {
        &self.zeta_r
    }
    /// The last step's e and S.
    pub fn telemetry(&self) -> &AdaptationTelemetry {
        &self.telemetry
    }

    /// Starts the reference at the measured state (ζ_r(0) = ζ(0)); zeroes the counters.
    pub fn reset(&mut self, zeta: &JointState) {
        self.zeta_r = *zeta;
        self.telemetry = AdaptationTelemetry::default();
    }

    /// Eq. 13: ν = Ψ_ζ ζ + Ψ_r r.
    #[inline]
    pub fn control(&self, zeta: &JointState, r: &JointVector) -> JointVector {
        self.gains.psi_zeta * zeta + self.gains.psi_r * r
    }

    /// κⱼ = ½ (‖(Ψ_ζ)ⱼ‖ + ‖(Ψ_r)ⱼ‖) (see "κ readout").
    pub fn stiffness(&self) -> JointVector {
        JointVector::from_fn(|j, _| {
            0.5 * (self.gains.psi_zeta.row(j).norm() + self.gains.psi_r.row(j).norm())
        })
    }

    /// Algorithm 1 step 10 (Eq. 14) and the reference model's step (Eq. 11) over `dt`, for a
    /// plant that received ν unclamped.
    pub fn update(&mut self, zeta: &JointState, r: &JointVector, dt: f64) {
        self.update_limited(zeta, r, dt, &JointVector::repeat(f64::INFINITY));
    }

    /// [`AdaptiveLaw::update`] for a plant whose joint j clamps ν to ±`torque_limit`ⱼ: while
    /// |νⱼ| > limitⱼ (ν = Eq. 13 at `zeta`, `r`, before this update), the gradient term of
    /// row j is skipped if it would increase |νⱼ| (its sign is −sign(B_rᵀPe)ⱼ).
    pub fn update_limited(
        &mut self,
        zeta: &JointState,
        r: &JointVector,
        dt: f64,
        torque_limit: &JointVector,
    ) {
        let nu = self.control(zeta, r);
        self.adapt(zeta, r, dt, &nu, torque_limit);
    }

    /// Algorithm 1 steps 9–10 at once: ν of Eq. 13 from the current gains, then
    /// [`AdaptiveLaw::update_limited`] with that ν (computed once); returns ν.
    pub fn control_and_update(
        &mut self,
        zeta: &JointState,
        r: &JointVector,
        dt: f64,
        torque_limit: &JointVector,
    ) -> JointVector {
        let nu = self.control(zeta, r);
        self.adapt(zeta, r, dt, &nu, torque_limit);
        nu
    }

    fn adapt(
        &mut self,
        zeta: &JointState,
        r: &JointVector,
        dt: f64,
        nu: &JointVector,
        torque_limit: &JointVector,
    ) {
        let p = &self.params;
        let reg = &self.regulation;
        let e = zeta - self.zeta_r;
        let e_adapt = reg.adapted_error(&e);
        let bpe = self.model.b_r_t_p() * e_adapt; // B_rᵀ P ẽ (n_j)
        let s = JointVector::from_fn(|j, _| reg.activation(e_adapt[j], p.epsilon[j], p.sigma[j]));
        let g = &mut self.gains;
        let t = &mut self.telemetry;
        for j in 0..NJ {
            // Δνⱼ from the gradient term is −λ (B_rᵀPe)ⱼ (‖ζ‖² or ‖r‖²) dt.
            let winds_up = nu[j].abs() > torque_limit[j] && nu[j] * bpe[j] < 0.0;
            let (lz, lr) = if winds_up {
                t.windup_freezes += 1;
                (0.0, 0.0)
            } else {
                (p.lambda_zeta[j], p.lambda_r[j])
            };
            let ups_z = reg.upsilon(g.psi_zeta.row(j).norm_squared(), p.kappa_star[j]);
            let ups_r = reg.upsilon(g.psi_r.row(j).norm_squared(), p.kappa_star[j]);
            let mut clipped = false;
            for k in 0..NS {
                let d = -lz * bpe[j] * zeta[k] - s[j] * ups_z * g.psi_zeta[(j, k)];
                let b = p.bound_of_zeta_column(k);
                let v = g.psi_zeta[(j, k)] + d * dt;
                clipped |= v.abs() > b;
                g.psi_zeta[(j, k)] = v.clamp(-b, b);
            }
            let b = p.bound_regulation;
            for k in 0..NJ {
                let d = -lr * bpe[j] * r[k] - s[j] * ups_r * g.psi_r[(j, k)];
                let v = g.psi_r[(j, k)] + d * dt;
                clipped |= v.abs() > b;
                g.psi_r[(j, k)] = v.clamp(-b, b);
            }
            t.box_projections += u64::from(clipped);
        }
        self.model.integrate(&mut self.zeta_r, r, dt);
        t.error = e;
        t.activation = s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::joint_state;

    /// One step of the loop implementation equals Eq. 14 written with matrices.
    #[test]
    fn update_matches_eq14_in_matrix_form() {
        let model = ReferenceModel::default();
        let params = AdaptationParams {
            form: AdaptationForm::Printed,
            sigma: [0.01; NJ],
            bound_position: f64::INFINITY,
            bound_velocity: f64::INFINITY,
            bound_regulation: f64::INFINITY,
            ..AdaptationParams::default()
        };
        let gains = AdaptiveGains {
            psi_zeta: SMatrix::from_fn(|i, j| 0.1 * (i as f64) - 0.05 * (j as f64) + 0.02),
            psi_r: Matrix4::from_fn(|i, j| 0.03 * (i + 2 * j) as f64 - 0.1),
        };
        let mut law = AdaptiveLaw::new(model, params, gains).unwrap();
        let zeta0 = joint_state(&JointVector::new(0.1, 0.2, 0.3, 0.4), &JointVector::zeros());
        law.reset(&zeta0);
        let zeta = joint_state(
            &JointVector::new(0.2, 0.1, 0.35, 0.5),
            &JointVector::new(0.5, -0.3, 0.2, 0.1),
        );
        let r = JointVector::new(0.3, 0.2, 0.1, 0.0);
        let dt = 1e-3;
        let e = zeta - zeta0;
        let lz = Matrix4::from_diagonal(&JointVector::from_column_slice(&params.lambda_zeta));
        let lr = Matrix4::from_diagonal(&JointVector::from_column_slice(&params.lambda_r));
        let s = Matrix4::from_diagonal(&JointVector::from_fn(|j, _| {
            (params.epsilon[j] - (-(e[j] * e[j]) / (2.0 * params.sigma[j].powi(2))).exp()).max(0.0)
        }));
        assert!(s.diagonal().iter().any(|v| *v > 0.0), "test exercises S");
        let ups = |m: &SMatrix<f64, NJ, NJ>| {
            Matrix4::from_diagonal(&JointVector::from_fn(|j, _| {
                params.kappa_star[j] * (1.0 - 1.0 / (m[(j, j)] + params.iota))
            }))
        };
        let uz = ups(&(gains.psi_zeta * gains.psi_zeta.transpose()));
        let ur = ups(&(gains.psi_r * gains.psi_r.transpose()));
        let bp = model.b_r().transpose() * model.p();
        let dz = -(lz * bp * e * zeta.transpose()) - s * uz * gains.psi_zeta;
        let dr = -(lr * bp * e * r.transpose()) - s * ur * gains.psi_r;
        // Eq. 13 uses the gains before the update.
        let nu = law.control(&zeta, &r);
        assert!((nu - (gains.psi_zeta * zeta + gains.psi_r * r)).amax() < 1e-15);
        let mut at_once = law;
        let unlimited = JointVector::repeat(f64::INFINITY);
        assert_eq!(at_once.control_and_update(&zeta, &r, dt, &unlimited), nu);
        law.update(&zeta, &r, dt);
        assert_eq!(at_once.gains(), law.gains());
        assert!((law.gains().psi_zeta - (gains.psi_zeta + dz * dt)).amax() < 1e-14);
        assert!((law.gains().psi_r - (gains.psi_r + dr * dt)).amax() < 1e-14);
        assert_eq!(law.telemetry().error, e);
        let g = law.gains();
        let kappa = 0.5 * (g.psi_zeta.row(1).norm() + g.psi_r.row(1).norm());
        assert_eq!(law.stiffness()[1], kappa);
    }

    #[test]
    fn epsilon_zero_switches_regulation_off() {
        let params = AdaptationParams {
            epsilon: [0.0; NJ],
            ..AdaptationParams::default()
        };
        let mut law =
            AdaptiveLaw::new(ReferenceModel::default(), params, AdaptiveGains::default()).unwrap();
        law.reset(&JointState::zeros());
        law.update(&JointState::from_element(1.0), &JointVector::zeros(), 1e-3);
        assert_eq!(law.telemetry().activation, JointVector::zeros());
    }

    #[test]
    fn rejects_bad_parameters_and_gains() {
        let m = ReferenceModel::default();
        let bad = AdaptationParams {
            lambda_r: [0.0; NJ],
            ..AdaptationParams::default()
        };
        assert!(AdaptiveLaw::new(m, bad, AdaptiveGains::default()).is_err());
        let mut g = AdaptiveGains::default();
        g.psi_r[(0, 0)] = f64::INFINITY;
        assert!(AdaptiveLaw::new(m, AdaptationParams::default(), g).is_err());
        for bound in [0.0, -1.0, f64::NAN] {
            let bad = AdaptationParams {
                bound_velocity: bound,
                ..AdaptationParams::default()
            };
            assert!(bad.validate().is_err(), "bound {bound}");
        }
        for dead_zone in [-0.01, AUTHORS_ERROR_CLIP, f64::NAN] {
            let bad = AdaptationParams {
                dead_zone,
                ..AdaptationParams::default()
            };
            assert!(bad.validate().is_err(), "dead zone {dead_zone} vs e_max");
        }
        // Gains outside the box: rejected at construction and by set_gains.
        let params = AdaptationParams::default();
        let mut g = AdaptiveGains::default();
        g.psi_zeta[(2, NJ + 1)] = 2.0 * params.bound_velocity;
        assert!(AdaptiveLaw::new(m, params, g).is_err());
        let mut law = AdaptiveLaw::new(m, params, AdaptiveGains::default()).unwrap();
        assert!(law.set_gains(g).is_err());
        assert_eq!(*law.gains(), AdaptiveGains::default());
    }

    /// A joint velocity that flips sign every cycle (the sampling-rate oscillation the thumb
    /// fell into): the gradient term grows the damping gains; the box stops them.
    fn drive_with_oscillation(params: AdaptationParams) -> AdaptiveGains {
        *drive_law_with_oscillation(params).gains()
    }

    fn drive_law_with_oscillation(params: AdaptationParams) -> AdaptiveLaw {
        let mut law =
            AdaptiveLaw::new(ReferenceModel::default(), params, AdaptiveGains::default()).unwrap();
        law.reset(&JointState::zeros());
        let r = JointVector::new(0.3, -0.2, 0.4, 0.1);
        for k in 0..20_000 {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let q = JointVector::new(0.2, -0.1, 0.3, 0.05);
            let qd = JointVector::new(20.0, -15.0, 25.0, 10.0) * sign;
            law.update(&joint_state(&q, &qd), &r, 1e-3);
        }
        law
    }

    #[test]
    fn the_gain_box_holds_under_a_sampling_rate_oscillation() {
        let params = AdaptationParams::default();
        let bounded = drive_with_oscillation(params);
        assert!(params.bounds_hold(&bounded));
        let most = bounded.psi_zeta.columns(NJ, NJ).amax();
        assert!(
            most > 0.99 * params.bound_velocity,
            "reaches the bound: {most}"
        );
        let unbounded = drive_with_oscillation(AdaptationParams {
            bound_position: f64::INFINITY,
            bound_velocity: f64::INFINITY,
            bound_regulation: f64::INFINITY,
            ..params
        });
        let most = unbounded.psi_zeta.columns(NJ, NJ).amax();
        assert!(
            most > 10.0 * params.bound_velocity,
            "without the box the damping gains run away: {most}"
        );
    }

    #[test]
    fn a_clamped_joint_does_not_wind_its_gains_up() {
        // No regulation term, so the only change is the gradient term.
        let params = AdaptationParams {
            epsilon: [0.0; NJ],
            ..AdaptationParams::default()
        };
        let mut gains = AdaptiveGains::default();
        gains.psi_r[(0, 0)] = 1.5; // ν₀ = 1.5 r₀ = 1.5 N·m, over a 0.7 N·m limit
        let limit = JointVector::repeat(0.7);
        let r = JointVector::new(1.0, 0.0, 0.0, 0.0);
        let q_r = JointState::zeros();
        let step = |zeta: &JointState, limited: bool| {
            let mut law = AdaptiveLaw::new(ReferenceModel::default(), params, gains).unwrap();
            law.reset(&q_r);
            if limited {
                law.update_limited(zeta, &r, 1e-3, &limit);
            } else {
                law.update(zeta, &r, 1e-3);
            }
            *law.gains()
        };
        // Joint 0 behind its reference (e₀ < 0, so (B_rᵀPe)₀ < 0): the gradient raises ν₀.
        let behind = joint_state(
            &JointVector::new(-0.1, 0.0, 0.0, 0.0),
            &JointVector::zeros(),
        );
        let free = step(&behind, false);
        assert!(
            free.psi_r[(0, 0)] > gains.psi_r[(0, 0)],
            "unlimited: winds up"
        );
        let held = step(&behind, true);
        assert_eq!(held.psi_r.row(0), gains.psi_r.row(0), "limited: frozen");
        assert_eq!(held.psi_zeta.row(0), gains.psi_zeta.row(0));
        // Ahead of it: the gradient lowers ν₀ back towards the limit and is kept.
        let ahead = joint_state(&JointVector::new(0.1, 0.0, 0.0, 0.0), &JointVector::zeros());
        let back = step(&ahead, true);
        assert!(back.psi_r[(0, 0)] < gains.psi_r[(0, 0)]);
        assert_eq!(back, step(&ahead, false));
    }

    /// Gains with every row of norm `n` (Ψ_ζ and Ψ_r alike), for the regulation tests.
    fn gains_with_row_norm(n: f64) -> AdaptiveGains {
        let zeta_row = [0.3, -0.2, 0.1, 0.4, 0.02, -0.01, 0.03, 0.01];
        let r_row = [0.5, 0.1, -0.3, 0.2];
        let nz = zeta_row.iter().map(|v: &f64| v * v).sum::<f64>().sqrt();
        let nr = r_row.iter().map(|v: &f64| v * v).sum::<f64>().sqrt();
        AdaptiveGains {
            psi_zeta: SMatrix::from_fn(|_, k| zeta_row[k] * n / nz),
            psi_r: Matrix4::from_fn(|_, k| r_row[k] * n / nr),
        }
    }

    fn row_norms(g: &AdaptiveGains) -> ([f64; NJ], [f64; NJ]) {
        (
            [0, 1, 2, 3].map(|j| g.psi_zeta.row(j).norm()),
            [0, 1, 2, 3].map(|j| g.psi_r.row(j).norm()),
        )
    }

    /// With no gradient (the measured state on its reference: e = 0, inside the dead zone),
    /// the authors' regulation relaxes every row norm to κⱼ*: n − κ* shrinks by (1 − s₀ dt)
    /// per step, from above and from below; the printed form leaves the gains where they are.
    #[test]
    fn with_zero_gradient_row_norms_converge_to_kappa_star_at_the_predicted_rate() {
        let dt = 1e-3;
        let steps = 4000;
        for n0 in [0.02, 0.6] {
            let params = AdaptationParams {
                form: AdaptationForm::Authors,
                ..AdaptationParams::default()
            };
            let mut law =
                AdaptiveLaw::new(ReferenceModel::default(), params, gains_with_row_norm(n0))
                    .unwrap();
            let zeta = JointState::zeros();
            law.reset(&zeta);
            for _ in 0..steps {
                law.update(&zeta, &JointVector::zeros(), dt);
            }
            let decay = (1.0 - params.activation_peak * dt).powi(steps);
            let (nz, nr) = row_norms(law.gains());
            for j in 0..NJ {
                let k = params.kappa_star[j];
                let predicted = k + (n0 - k) * decay;
                assert!(
                    (nz[j] - predicted).abs() < 1e-9,
                    "Ψ_ζ row {j}: {} vs {predicted}",
                    nz[j]
                );
                assert!(
                    (nr[j] - predicted).abs() < 1e-9,
                    "Ψ_r row {j}: {} vs {predicted}",
                    nr[j]
                );
                assert!((law.stiffness()[j] - predicted).abs() < 1e-9);
            }
            assert_eq!(law.telemetry().activation, JointVector::repeat(0.5));
            // The printed form: S = 0 at e = 0, so nothing moves.
            let printed = AdaptationParams {
                form: AdaptationForm::Printed,
                ..params
            };
            let mut law =
                AdaptiveLaw::new(ReferenceModel::default(), printed, gains_with_row_norm(n0))
                    .unwrap();
            law.reset(&zeta);
            for _ in 0..steps {
                law.update(&zeta, &JointVector::zeros(), dt);
            }
            assert_eq!(*law.gains(), gains_with_row_norm(n0));
        }
    }

    /// Far from the reference the printed form only leaks the gains towards 0: a row that
    /// starts at κ* loses norm, whatever κ* is.
    #[test]
    fn the_printed_form_never_draws_a_row_to_kappa_star() {
        let params = AdaptationParams {
            form: AdaptationForm::Printed,
            lambda_zeta: [1e-9; NJ],
            lambda_r: [1e-9; NJ],
            ..AdaptationParams::default()
        };
        let start = gains_with_row_norm(0.15);
        let mut law = AdaptiveLaw::new(ReferenceModel::default(), params, start).unwrap();
        law.reset(&JointState::zeros());
        // Position error 0.2 rad on every joint: S = ε (fully on); the reference stays put.
        let zeta = joint_state(&JointVector::repeat(0.2), &JointVector::zeros());
        for _ in 0..2000 {
            law.update(&zeta, &JointVector::repeat(0.2), 1e-3);
        }
        let (nz, _) = row_norms(law.gains());
        assert!(nz.iter().all(|n| *n < 0.15), "{nz:?}");
    }

    /// A constant gradient outside the dead zone: the row norms settle at
    /// κⱼ* + |gⱼ| ‖ξ‖ / Sⱼⱼ (the fixed-point bias of the authors' form).
    #[test]
    fn the_fixed_point_bias_matches_its_formula() {
        use crate::joint_control::impedance_regulation::fixed_point_norm;
        let model = ReferenceModel::default();
        let params = AdaptationParams {
            form: AdaptationForm::Authors,
            lambda_zeta: [0.1; NJ],
            lambda_r: [0.1; NJ],
            bound_position: f64::INFINITY,
            bound_velocity: f64::INFINITY,
            bound_regulation: f64::INFINITY,
            ..AdaptationParams::default()
        };
        // From zero gains every row grows along its constant gradient's direction (a row
        // started elsewhere turns towards it only at the slow rate S Υ).
        let mut law = AdaptiveLaw::new(model, params, AdaptiveGains::default()).unwrap();
        // ζ_r = [q₀; 0] with r = q₀ is an equilibrium of Eq. 11, so e stays constant.
        let q0 = JointVector::new(0.3, 0.5, 0.4, 0.2);
        law.reset(&joint_state(&q0, &JointVector::zeros()));
        // Small position errors (S near s₀), velocity errors that leave the dead zone.
        let dq = JointVector::new(0.01, -0.005, 0.008, 0.004);
        let dqd = JointVector::new(0.03, -0.04, 0.02, 0.03);
        let zeta = joint_state(&(q0 + dq), &dqd);
        let e = zeta - joint_state(&q0, &JointVector::zeros());
        assert!(e.norm() > params.dead_zone && e.norm() < params.error_clip);
        for _ in 0..60_000 {
            law.update(&zeta, &q0, 1e-3);
        }
        assert!((law.reference_state() - joint_state(&q0, &JointVector::zeros())).amax() < 1e-12);
        let bpe = model.b_r_t_p() * e;
        let (nz, nr) = row_norms(law.gains());
        for j in 0..NJ {
            let s = law.telemetry().activation[j];
            let kz = fixed_point_norm(
                params.kappa_star[j],
                params.lambda_zeta[j] * bpe[j],
                zeta.norm(),
                s,
            );
            let kr = fixed_point_norm(
                params.kappa_star[j],
                params.lambda_r[j] * bpe[j],
                q0.norm(),
                s,
            );
            assert!(
                kz > params.kappa_star[j] * 1.05,
                "the test has a visible bias: {kz}"
            );
            assert!(
                (nz[j] - kz).abs() < 1e-6 * kz,
                "Ψ_ζ row {j}: {} vs {kz}",
                nz[j]
            );
            assert!(
                (nr[j] - kr).abs() < 1e-6 * kr,
                "Ψ_r row {j}: {} vs {kr}",
                nr[j]
            );
        }
    }

    #[test]
    fn the_counters_say_when_the_box_and_the_anti_windup_act() {
        let params = AdaptationParams::default();
        let mut law =
            AdaptiveLaw::new(ReferenceModel::default(), params, AdaptiveGains::default()).unwrap();
        law.reset(&JointState::zeros());
        law.update(&JointState::zeros(), &JointVector::zeros(), 1e-3);
        assert_eq!(law.telemetry().box_projections, 0);
        assert_eq!(law.telemetry().windup_freezes, 0);
        let osc = drive_law_with_oscillation(params);
        assert!(params.bounds_hold(osc.gains()));
        let hits = osc.telemetry().box_projections;
        assert!(hits > 0 && hits <= 4 * 20_000, "{hits}");
        assert_eq!(osc.telemetry().windup_freezes, 0, "no limit, no freeze");
        // Behind its reference with ν over a 0.7 N·m limit: joint 0's gradient is frozen.
        let mut g = AdaptiveGains::default();
        g.psi_r[(0, 0)] = 1.5;
        let mut law = AdaptiveLaw::new(ReferenceModel::default(), params, g).unwrap();
        law.reset(&JointState::zeros());
        let behind = joint_state(
            &JointVector::new(-0.1, 0.0, 0.0, 0.0),
            &JointVector::zeros(),
        );
        law.update_limited(
            &behind,
            &JointVector::new(1.0, 0.0, 0.0, 0.0),
            1e-3,
            &JointVector::repeat(0.7),
        );
        assert_eq!(law.telemetry().windup_freezes, 1);
    }
}
