//! Section IV-C1: the coupling variable of n_f fingers.

/// Eq. 10: z^c = (z^d + Σᵢ αᵢ) / (n_f + 1), over the coupled fingers' measured relative
/// distances `alphas` (n_f = `alphas.len()`; with no coupled finger z^c = z^d).
#[inline]
#[doc(alias = "Eq. 10")]
pub fn coupling_variable(z_desired: f64, alphas: &[f64]) -> f64 {
    (z_desired + alphas.iter().sum::<f64>()) / (alphas.len() as f64 + 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn average_of_desired_and_measured() {
        assert_eq!(coupling_variable(0.5, &[]), 0.5);
        assert!((coupling_variable(0.0, &[1.0, 1.0, 1.0]) - 0.75).abs() < 1e-15);
    }
}
