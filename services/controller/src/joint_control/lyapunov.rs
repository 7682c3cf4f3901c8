//! The continuous Lyapunov equation P A + Aᵀ P = −Q (Theorem 4, Appendix A-A Eq. 18).

use nalgebra::{DMatrix, DVector, SMatrix};

use crate::error::ControllerError;

/// Solves P A + Aᵀ P = −Q for symmetric P by vectorisation:
/// (I ⊗ Aᵀ + Aᵀ ⊗ I) vec(P) = −vec(Q), an n² × n² LU solve (64 × 64 for n = 8). Run once
/// at construction, never per cycle.
///
/// Returns an error unless the solution is symmetric positive definite, which for Q ≻ 0 holds
/// exactly when A is Hurwitz.
#[doc(alias = "Eq. 18")]
pub fn solve_lyapunov<const N: usize>(
    a: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
) -> Result<SMatrix<f64, N, N>, ControllerError> {
    if !a.iter().chain(q.iter()).all(|v| v.is_finite()) {
        return Err(ControllerError::NonFinite("Lyapunov equation input"));
    }
    if (q - q.transpose()).amax() > 1e-12 * q.amax().max(1.0) || q.cholesky().is_none() {
        return Err(ControllerError::Lyapunov(
            "Q must be symmetric positive definite",
        ));
    }
    let n = N;
    let at = a.transpose();
    let mut m = DMatrix::<f64>::zeros(n * n, n * n);
    // Column-major vec: vec(X)[i + n j] = X[(i, j)].
    // vec(Aᵀ P) = (I ⊗ Aᵀ) vec(P); vec(P A) = (Aᵀ ⊗ I) vec(P).
    for j in 0..n {
        for i in 0..n {
            let row = i + n * j;
            for k in 0..n {
                // (Aᵀ P)[i, j] = Σ_k Aᵀ[i, k] P[k, j]
                m[(row, k + n * j)] += at[(i, k)];
                // (P A)[i, j] = Σ_k P[i, k] A[k, j]
                m[(row, i + n * k)] += a[(k, j)];
            }
        }
    }
    let rhs = DVector::<f64>::from_iterator(n * n, q.iter().map(|v| -v));
    let sol = m.lu().solve(&rhs).ok_or(ControllerError::Lyapunov(
        "singular: A and −A share an eigenvalue",
    ))?;
    let mut p = SMatrix::<f64, N, N>::from_column_slice(sol.as_slice());
    p = (p + p.transpose()) * 0.5;
    if !p.iter().all(|v| v.is_finite()) {
        return Err(ControllerError::Lyapunov("solution is not finite"));
    }
    if p.cholesky().is_none() {
        return Err(ControllerError::Lyapunov(
            "P is not positive definite: A is not Hurwitz",
        ));
    }
    Ok(p)
}

/// ‖P A + Aᵀ P + Q‖_max, the residual of the Lyapunov equation.
pub fn lyapunov_residual<const N: usize>(
    a: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    p: &SMatrix<f64, N, N>,
) -> f64 {
    (p * a + a.transpose() * p + q).amax()
}
