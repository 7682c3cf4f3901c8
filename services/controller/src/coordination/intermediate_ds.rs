//! Section IV-A: the intermediate dynamics of the relative-distance variable z.

use crate::error::{ControllerError, ensure_positive};

/// Eq. 5: ż = g(z, z^d) = −β₁ (1 − e^{−β₂(z − z^d)}) / (1 + e^{−β₂(z − z^d)}).
///
/// The paper's choice (Section IV-B3) is β₁ = 1, β₂ = 5, the [`Default`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[doc(alias = "Eq. 5")]
pub struct IntermediateDs {
    beta1: f64,
    beta2: f64,
}

impl Default for IntermediateDs {
    fn default() -> Self {
        Self {
            beta1: 1.0,
            beta2: 5.0,
        }
    }
}

impl IntermediateDs {
    /// Eq. 5 with gains β₁ > 0, β₂ > 0.
    pub fn new(beta1: f64, beta2: f64) -> Result<Self, ControllerError> {
        ensure_positive(beta1, "beta1")?;
        ensure_positive(beta2, "beta2")?;
        Ok(Self { beta1, beta2 })
    }

    /// β₁ (the largest speed |ż|).
    pub fn beta1(&self) -> f64 {
        self.beta1
    }

    /// β₂ (the slope at z = z^d is β₁β₂/2).
    pub fn beta2(&self) -> f64 {
        self.beta2
    }

    /// Eq. 5: ż = g(z, z^d). Evaluated as −β₁ tanh(β₂(z − z^d)/2), which is the same function
    /// ((1 − e^{−u})/(1 + e^{−u}) = tanh(u/2)) without overflow for large |z − z^d|.
    #[inline]
    pub fn velocity(&self, z: f64, z_desired: f64) -> f64 {
        -self.beta1 * (0.5 * self.beta2 * (z - z_desired)).tanh()
    }

    /// Remark 1: one-step integration z = g(z', z^d) δ + z'.
    #[inline]
    pub fn integrate_step(&self, z_prime: f64, z_desired: f64, delta: f64) -> f64 {
        self.velocity(z_prime, z_desired) * delta + z_prime
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_printed_form() {
        let g = IntermediateDs::new(1.3, 4.0).unwrap();
        for &(z, zd) in &[(0.0, 1.0), (0.7, 0.2), (0.5, 0.5), (-3.0, 0.9)] {
            let u: f64 = g.beta2() * (z - zd);
            let printed = -g.beta1() * (1.0 - (-u).exp()) / (1.0 + (-u).exp());
            assert!((g.velocity(z, zd) - printed).abs() < 1e-12);
        }
        assert_eq!(g.velocity(0.5, 0.5), 0.0);
    }

    #[test]
    fn rejects_bad_gains() {
        assert!(IntermediateDs::new(0.0, 5.0).is_err());
        assert!(IntermediateDs::new(1.0, f64::NAN).is_err());
    }
}
