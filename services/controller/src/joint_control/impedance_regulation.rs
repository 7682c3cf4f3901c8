//! Eq. 14's impedance (stiffness) regulation term −S Υ Ψ, in the two readings the controller
//! offers: the equation as printed and the first author's implementation.
//!
//! # The printed form
//! ```text
//! Sⱼⱼ = max(0, εⱼ − exp(−eⱼ² / (2σⱼ²)))        (the printed exponent has εⱼ; read as eⱼ)
//! Υⱼⱼ = κⱼ* (1 − 1 / ((Ψ Ψᵀ)ⱼⱼ + ι))
//! ```
//! S is on only *outside* the tolerance (|eⱼ| ≳ 2.8 σⱼ) and never above εⱼ = 0.02, and with
//! ι ≥ 1 the term is a leakage towards Ψ = 0 whose rate κ* scales: nothing draws a gain
//! towards κ*, so the stiffness of Fig. 8 stays near 0.
//!
//! # The authors' form (fkhadivar/allegro_toolkit, `Adaptive::update`)
//! Per joint row j of Ψ ∈ {Ψ_ζ, Ψ_r}, with ξ = ζ or r:
//! ```text
//! ẽ   = clip(e): e · e_max/‖e‖ if ‖e‖ > e_max, 0 if ‖e‖ < e_dz, e otherwise
//! Sⱼⱼ = s₀ exp(−ẽⱼ² / (2εⱼ²))                    (on *inside* the band, as the text says)
//! Υⱼⱼ = 1 − κⱼ* / ‖Ψⱼ‖   (0 while ‖Ψⱼ‖ < n_min: the term is off for a zero row)
//! Ψ̇ⱼ  = −λⱼ (B_rᵀ P ẽ)ⱼ ξᵀ − Sⱼⱼ Υⱼⱼ Ψⱼ
//! ```
//! **Fixed point.** With no gradient (ẽ = 0 inside the dead zone) the row keeps its direction
//! and its norm n = ‖Ψⱼ‖ obeys ṅ = −Sⱼⱼ (n − κⱼ*): it relaxes to κⱼ* at rate Sⱼⱼ = s₀
//! (explicit Euler over dt: n − κ* shrinks by exactly (1 − s₀ dt) per step). With a constant
//! gradient gⱼ = λⱼ (B_rᵀ P ẽ)ⱼ and regressor ξ the steady row is Ψⱼ = −(gⱼ / (Sⱼⱼ Υⱼⱼ)) ξᵀ,
//! so Sⱼⱼ (n − κⱼ*) = |gⱼ| ‖ξ‖: the norm settles at κⱼ* + |gⱼ| ‖ξ‖ / Sⱼⱼ, above κ* by the bias
//! the remaining gradient leaves. Outside the band S → 0 and the MRAC gradient dominates.
//! The dead zone is what lets the regulation act: below e_dz the gradient is exactly 0.
//!
//! The authors' values: s₀ = 0.5, εⱼ = 0.02 (their kernel width), e_max = 0.5, n_min = 10⁻³;
//! their dead zone, a tenth of e_max on an error ≈ 5 ‖q − q^d‖, is 0.01 rad of joint-position
//! error, and e_dz = 0.01 here (`AUTHORS_DEAD_ZONE`); their κ* is the
//! paper's [0.15, 0.12, 0.1, 0.05].

use crate::types::JointState;

/// Which reading of Eq. 14's regulation term (and of the error it adapts on).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AdaptationForm {
    /// Eq. 14 as printed (S outside the band, Υ a leakage towards 0), e unclipped.
    Printed,
    /// The first author's implementation, the default: S inside the band, Υ with κ* as the
    /// row norm's target, e clipped with a dead zone.
    #[default]
    Authors,
}

impl AdaptationForm {
    /// The name used on the command line and in telemetry.
    pub fn name(self) -> &'static str {
        match self {
            AdaptationForm::Printed => "printed",
            AdaptationForm::Authors => "authors",
        }
    }
}

/// The constants of the regulation term (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Regulation {
    /// Which reading.
    pub form: AdaptationForm,
    /// s₀, the peak of S (authors' form).
    pub activation_peak: f64,
    /// e_max, the error's norm clip (authors' form).
    pub error_clip: f64,
    /// e_dz: errors with ‖e‖ < e_dz are zeroed (authors' form).
    pub dead_zone: f64,
    /// n_min: rows with a smaller norm have Υ = 0 (authors' form).
    pub norm_floor: f64,
    /// ι of the printed Υ.
    pub iota: f64,
}

impl Regulation {
    /// The error the laws adapt on: e itself (printed) or e clipped with the dead zone.
    #[inline]
    pub fn adapted_error(&self, e: &JointState) -> JointState {
        match self.form {
            AdaptationForm::Printed => *e,
            AdaptationForm::Authors => {
                let n = e.norm();
                if n > self.error_clip {
                    e * (self.error_clip / n)
                } else if n < self.dead_zone {
                    JointState::zeros()
                } else {
                    *e
                }
            }
        }
    }

    /// Sⱼⱼ for joint error `ej` (position part of the adapted error), tolerance εⱼ and, for
    /// the printed form, width σⱼ. εⱼ = 0 switches the regulation off in both forms.
    #[inline]
    pub fn activation(&self, ej: f64, epsilon: f64, sigma: f64) -> f64 {
        if epsilon <= 0.0 {
            return 0.0;
        }
        match self.form {
            AdaptationForm::Printed => {
                (epsilon - (-(ej * ej) / (2.0 * sigma * sigma)).exp()).max(0.0)
            }
            AdaptationForm::Authors => {
                self.activation_peak * (-(ej * ej) / (2.0 * epsilon * epsilon)).exp()
            }
        }
    }

    /// Υⱼⱼ for a row of squared norm `row_norm_sq` and desired stiffness κⱼ*.
    #[inline]
    pub fn upsilon(&self, row_norm_sq: f64, kappa_star: f64) -> f64 {
        match self.form {
            AdaptationForm::Printed => kappa_star * (1.0 - 1.0 / (row_norm_sq + self.iota)),
            AdaptationForm::Authors => {
                let n = row_norm_sq.sqrt();
                if n < self.norm_floor {
                    0.0
                } else {
                    1.0 - kappa_star / n
                }
            }
        }
    }
}

/// The steady row norm the authors' law settles at under a constant gradient gⱼ (already
/// multiplied by λⱼ) and regressor norm ‖ξ‖, with activation Sⱼⱼ > 0: κⱼ* + |gⱼ| ‖ξ‖ / Sⱼⱼ.
pub fn fixed_point_norm(kappa_star: f64, gradient: f64, regressor_norm: f64, s: f64) -> f64 {
    kappa_star + gradient.abs() * regressor_norm / s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn authors() -> Regulation {
        Regulation {
            form: AdaptationForm::Authors,
            activation_peak: 0.5,
            error_clip: 0.5,
            dead_zone: 0.05,
            norm_floor: 1e-3,
            iota: 1.0,
        }
    }

    #[test]
    fn the_dead_zone_zeroes_and_the_clip_caps_the_error() {
        let r = authors();
        let small = JointState::from_element(0.04 / (8f64).sqrt()); // ‖e‖ = 0.04 < 0.05
        assert_eq!(r.adapted_error(&small), JointState::zeros());
        let mid = JointState::from_element(0.2 / (8f64).sqrt());
        assert_eq!(r.adapted_error(&mid), mid);
        let big = JointState::from_element(3.0);
        let clipped = r.adapted_error(&big);
        assert!((clipped.norm() - 0.5).abs() < 1e-12);
        assert!(
            (clipped.normalize() - big.normalize()).amax() < 1e-12,
            "direction kept"
        );
        let printed = Regulation {
            form: AdaptationForm::Printed,
            ..r
        };
        assert_eq!(printed.adapted_error(&big), big);
        assert_eq!(printed.adapted_error(&small), small);
    }

    #[test]
    fn s_is_on_inside_the_band_in_the_authors_form_and_outside_it_as_printed() {
        let a = authors();
        let p = Regulation {
            form: AdaptationForm::Printed,
            ..a
        };
        assert_eq!(a.activation(0.0, 0.02, 0.02), 0.5);
        assert!(a.activation(0.1, 0.02, 0.02) < 1e-5);
        assert_eq!(p.activation(0.0, 0.02, 0.02), 0.0);
        assert!((p.activation(0.1, 0.02, 0.02) - 0.02).abs() < 1e-5);
        assert_eq!(a.activation(0.0, 0.0, 0.02), 0.0, "ε = 0 switches it off");
        assert_eq!(p.activation(1.0, 0.0, 0.02), 0.0);
    }

    #[test]
    fn upsilon_targets_kappa_star_in_the_authors_form() {
        let a = authors();
        assert_eq!(a.upsilon(0.0, 0.15), 0.0, "off for a zero row");
        assert!(a.upsilon(0.1 * 0.1, 0.15) < 0.0, "grows a row below κ*");
        assert!(a.upsilon(0.15 * 0.15, 0.15).abs() < 1e-12);
        assert!(a.upsilon(0.3 * 0.3, 0.15) > 0.0, "shrinks a row above κ*");
        let p = Regulation {
            form: AdaptationForm::Printed,
            ..a
        };
        assert!(
            p.upsilon(0.1 * 0.1, 0.15) >= 0.0,
            "printed: never grows a row (ι = 1)"
        );
    }
}
