//! Small dense linear algebra on flat row-major `d × d` slices, writing into caller buffers
//! (the sampler preallocates them once; nothing here allocates).

/// In-place Cholesky factorisation `A = L Lᵀ` of a symmetric positive-definite matrix; on
/// success the lower triangle holds L and the strict upper triangle is zeroed.
/// Fails (returning the failing pivot) when A is not numerically positive definite.
pub fn cholesky_in_place(a: &mut [f64], d: usize) -> Result<(), usize> {
    for j in 0..d {
        let mut diag = a[j * d + j];
        for k in 0..j {
            diag -= a[j * d + k] * a[j * d + k];
        }
        if !(diag > 0.0 && diag.is_finite()) {
            return Err(j);
        }
        let ljj = diag.sqrt();
        a[j * d + j] = ljj;
        for i in j + 1..d {
            let mut s = a[i * d + j];
            for k in 0..j {
                s -= a[i * d + k] * a[j * d + k];
            }
            a[i * d + j] = s / ljj;
        }
        for k in j + 1..d {
            a[j * d + k] = 0.0;
        }
    }
    Ok(())
}

/// Inverse of a lower-triangular matrix into `out` (lower triangular too).
pub fn invert_lower(l: &[f64], out: &mut [f64], d: usize) {
    out.iter_mut().for_each(|v| *v = 0.0);
    for j in 0..d {
        out[j * d + j] = 1.0 / l[j * d + j];
        for i in j + 1..d {
            let mut s = 0.0;
            for k in j..i {
                s += l[i * d + k] * out[k * d + j];
            }
            out[i * d + j] = -s / l[i * d + i];
        }
    }
}

/// `out = aᵀ b` for upper-triangular `a` (so `aᵀ` is lower) and lower-triangular `b`; the
/// product is lower triangular.
pub fn upper_transpose_times_lower(a: &[f64], b: &[f64], out: &mut [f64], d: usize) {
    out.iter_mut().for_each(|v| *v = 0.0);
    for i in 0..d {
        for j in 0..=i {
            let mut s = 0.0;
            // (aᵀ)_ik = a_ki, nonzero for k ≤ i; b_kj nonzero for k ≥ j.
            for k in j..=i {
                s += a[k * d + i] * b[k * d + j];
            }
            out[i * d + j] = s;
        }
    }
}

/// Solves `l x = rhs` in place for lower-triangular `l` (forward substitution).
pub fn solve_lower_in_place(l: &[f64], x: &mut [f64], d: usize) {
    for i in 0..d {
        let mut s = x[i];
        for k in 0..i {
            s -= l[i * d + k] * x[k];
        }
        x[i] = s / l[i * d + i];
    }
}

/// Solves `lᵀ x = rhs` in place for lower-triangular `l` (back substitution with the upper
/// triangular `lᵀ`; equivalently `x` solves the row-vector system `xᵀ l = rhsᵀ`).
pub fn solve_lower_transpose_in_place(l: &[f64], x: &mut [f64], d: usize) {
    for i in (0..d).rev() {
        let mut s = x[i];
        for k in i + 1..d {
            s -= l[k * d + i] * x[k];
        }
        x[i] = s / l[i * d + i];
    }
}

/// `out = l v` for lower-triangular `l`.
pub fn lower_times_vector(l: &[f64], v: &[f64], out: &mut [f64], d: usize) {
    for i in 0..d {
        let mut s = 0.0;
        for k in 0..=i {
            s += l[i * d + k] * v[k];
        }
        out[i] = s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matmul(a: &[f64], b: &[f64], d: usize) -> Vec<f64> {
        let mut c = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..d {
                for k in 0..d {
                    c[i * d + j] += a[i * d + k] * b[k * d + j];
                }
            }
        }
        c
    }

    fn transpose(a: &[f64], d: usize) -> Vec<f64> {
        let mut t = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..d {
                t[j * d + i] = a[i * d + j];
            }
        }
        t
    }

    #[test]
    fn cholesky_inverse_and_solve_agree() {
        let d = 3;
        let a = vec![4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
        let mut l = a.clone();
        cholesky_in_place(&mut l, d).unwrap();
        let back = matmul(&l, &transpose(&l, d), d);
        for (x, y) in back.iter().zip(&a) {
            assert!((x - y).abs() < 1e-12);
        }
        let mut li = vec![0.0; 9];
        invert_lower(&l, &mut li, d);
        let id = matmul(&l, &li, d);
        for i in 0..d {
            for j in 0..d {
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((id[i * d + j] - e).abs() < 1e-12);
            }
        }
        let mut x = vec![1.0, -2.0, 0.5];
        let rhs = x.clone();
        solve_lower_in_place(&l, &mut x, d);
        let mut lx = vec![0.0; 3];
        lower_times_vector(&l, &x, &mut lx, d);
        for (p, q) in lx.iter().zip(&rhs) {
            assert!((p - q).abs() < 1e-12);
        }
        let mut x = vec![0.3, 1.0, -0.7];
        let rhs = x.clone();
        solve_lower_transpose_in_place(&l, &mut x, d);
        let lt = transpose(&l, d);
        for i in 0..d {
            let v: f64 = (0..d).map(|k| lt[i * d + k] * x[k]).sum();
            assert!((v - rhs[i]).abs() < 1e-12);
        }
        // aᵀ b with a upper = lᵀ, b = li: lᵀᵀ li = l li = I.
        let u = transpose(&l, d);
        let mut out = vec![0.0; 9];
        upper_transpose_times_lower(&u, &li, &mut out, d);
        for i in 0..d {
            assert!((out[i * d + i] - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn cholesky_rejects_indefinite() {
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        assert_eq!(cholesky_in_place(&mut a, 2), Err(1));
    }
}
