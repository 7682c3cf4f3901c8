//! The force-closure LP of Eq. 15 in clarabel's standard form.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;
use nalgebra::DMatrix;

/// The force-closure LP of Eq. 15 in clarabel's standard form.
///
/// Eq. 15: maximize η s.t. Gλ = 0, Fλ − 1η ≥ 0, η ≥ 0, eλ ≤ n_f, with e = [e_1 … e_{n_f}],
/// e_i = [1, 0, 0] (sum of normal forces). clarabel solves min ½xᵀPx + qᵀx s.t. Ax + s = b,
/// s ∈ K. Here x = [λ_1; …; λ_{n_f}; η] (3n_f + 1), P = 0, q = [0; −1], and the rows of A are
///
/// | rows              | A            | b   | cone         | meaning            |
/// |-------------------|--------------|-----|--------------|--------------------|
/// | d (3 or 6)        | [G, 0]       | 0   | zero         | Gλ = 0             |
/// | m n_f             | [−F, 1]      | 0   | non-negative | Fλ − 1η ≥ 0        |
/// | 1                 | [0, −1]      | 0   | non-negative | η ≥ 0              |
/// | 1                 | [e, 0]       | n_f | non-negative | eλ ≤ n_f           |
///
/// The sparsity pattern depends only on (n_f, d, m) and keeps every entry of G and of the
/// F_i blocks as a structural entry (even when its value is 0), so a new grasp of the same
/// shape is a pure value update of A (`DefaultSolver::update_A`).
///
/// Shape of one LP: contacts, wrench rows, facets per contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LpLayout {
    pub n: usize,
    pub d: usize,
    pub m: usize,
}

impl LpLayout {
    pub fn n_vars(&self) -> usize {
        3 * self.n + 1
    }

    pub fn n_rows(&self) -> usize {
        self.d + self.m * self.n + 2
    }

    fn eta_row(&self) -> usize {
        self.d + self.m * self.n
    }

    /// A with the fixed sparsity pattern and zero values.
    pub fn pattern(&self) -> CscMatrix<f64> {
        let (n, d, m) = (self.n, self.d, self.m);
        let mut colptr = Vec::with_capacity(self.n_vars() + 1);
        let mut rowval = Vec::new();
        colptr.push(0);
        for j in 0..3 * n {
            let i = j / 3;
            rowval.extend(0..d);
            rowval.extend(d + m * i..d + m * (i + 1));
            if j % 3 == 0 {
                rowval.push(self.eta_row() + 1);
            }
            colptr.push(rowval.len());
        }
        rowval.extend(d..d + m * n);
        rowval.push(self.eta_row());
        colptr.push(rowval.len());
        let nnz = rowval.len();
        CscMatrix::new(self.n_rows(), self.n_vars(), colptr, rowval, vec![0.0; nnz])
    }

    /// Write the values of A for (G, F) in the order of [`LpLayout::pattern`].
    pub fn write_values(&self, g: &DMatrix<f64>, f: &DMatrix<f64>, nzval: &mut [f64]) {
        let (n, d, m) = (self.n, self.d, self.m);
        let mut k = 0;
        for j in 0..3 * n {
            let i = j / 3;
            for r in 0..d {
                nzval[k] = g[(r, j)];
                k += 1;
            }
            for r in m * i..m * (i + 1) {
                nzval[k] = -f[(r, j)];
                k += 1;
            }
            if j % 3 == 0 {
                nzval[k] = 1.0;
                k += 1;
            }
        }
        for _ in 0..m * n {
            nzval[k] = 1.0;
            k += 1;
        }
        nzval[k] = -1.0;
        debug_assert_eq!(k + 1, nzval.len());
    }

    /// q = [0; −1]: minimise −η.
    pub fn q(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.n_vars()];
        q[3 * self.n] = -1.0;
        q
    }

    /// b = [0; …; 0; n_f].
    pub fn b(&self) -> Vec<f64> {
        let mut b = vec![0.0; self.n_rows()];
        b[self.eta_row() + 1] = self.n as f64;
        b
    }

    pub fn cones(&self) -> Vec<SupportedConeT<f64>> {
        vec![
            SupportedConeT::ZeroConeT(self.d),
            SupportedConeT::NonnegativeConeT(self.m * self.n + 2),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_reproduce_the_constraint_rows() {
        let layout = LpLayout { n: 2, d: 3, m: 4 };
        let g = DMatrix::from_fn(3, 6, |r, c| (r * 6 + c) as f64 + 1.0);
        let f = DMatrix::from_fn(8, 6, |r, c| {
            if r / 4 == c / 3 {
                (r + 10 * c) as f64
            } else {
                0.0
            }
        });
        let mut a = layout.pattern();
        assert!(a.check_format().is_ok());
        layout.write_values(&g, &f, &mut a.nzval);
        // dense A from the CSC data
        let mut dense = DMatrix::zeros(layout.n_rows(), layout.n_vars());
        for col in 0..a.n {
            for k in a.colptr[col]..a.colptr[col + 1] {
                dense[(a.rowval[k], col)] = a.nzval[k];
            }
        }
        assert_eq!(dense.view((0, 0), (3, 6)), g);
        assert_eq!(dense.view((3, 0), (8, 6)), -&f);
        assert!(dense.view((3, 6), (8, 1)).iter().all(|v| *v == 1.0));
        assert_eq!(dense[(11, 6)], -1.0);
        let e: Vec<f64> = dense.row(12).iter().copied().collect();
        assert_eq!(e, vec![1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
        assert_eq!(layout.b()[12], 2.0);
    }
}
