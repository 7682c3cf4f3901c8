//! Contact model (Section VI-A5): hard-finger contacts with Coulomb friction
//! μ = μ_n − tan(ε_nm), linearised as an inscribed pyramid: the friction-cone matrix F.

use std::f64::consts::PI;

use nalgebra::{DMatrix, Vector3};

use crate::error::{GraspError, check_finite};

/// Test-set absolute error of the paper's contact-normal estimator, Table IV: 5.70° (mean).
pub const TABLE_IV_NORMAL_ERROR_DEG: f64 = 5.70;

/// Friction coefficient of the contact model, μ = μ_n − tan(ε_nm) (Section VI-A5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    nominal: f64,
    normal_error: f64,
    effective: f64,
}

impl Friction {
    /// μ = μ_n − tan(ε_nm), with μ_n the nominal friction and ε_nm ∈ [0, π/2) the absolute
    /// contact-normal estimation error in radians. Rejects NaN/inf and μ ≤ 0.
    pub fn new(nominal: f64, normal_error_rad: f64) -> Result<Self, GraspError> {
        check_finite(&[nominal], || "nominal friction mu_n".into())?;
        check_finite(&[normal_error_rad], || "contact-normal error eps_nm".into())?;
        if !(0.0..PI / 2.0).contains(&normal_error_rad) {
            return Err(GraspError::InvalidNormalError(normal_error_rad));
        }
        let effective = nominal - normal_error_rad.tan();
        if effective <= 0.0 {
            return Err(GraspError::NonPositiveFriction {
                nominal,
                normal_error: normal_error_rad,
                effective,
            });
        }
        Ok(Self {
            nominal,
            normal_error: normal_error_rad,
            effective,
        })
    }

    /// A friction coefficient with no normal-estimation error (ε_nm = 0).
    pub fn exact(mu: f64) -> Result<Self, GraspError> {
        Self::new(mu, 0.0)
    }

    /// μ_n.
    pub fn nominal(&self) -> f64 {
        self.nominal
    }

    /// ε_nm (rad).
    pub fn normal_error(&self) -> f64 {
        self.normal_error
    }

    /// μ = μ_n − tan(ε_nm) > 0, the value used in F.
    pub fn mu(&self) -> f64 {
        self.effective
    }
}

/// Linearisation of the hard-finger Coulomb cone {‖(f_t, f_o)‖ ≤ μ f_n} by an m-sided pyramid
/// inscribed in it.
///
/// Vertices (edges of the pyramid) lie on the Coulomb cone at tangential angles
/// θ_j = 2πj/m, j = 0..m−1, measured in the tangent plane from t̂ toward ô; so for even m the
/// pyramid contains ±t̂ and the in-plane friction of a planar grasp is exact.
/// Facet k (between vertices k and k+1) has outward tangential normal d_k = (cos φ_k, sin φ_k),
/// φ_k = (2k+1)π/m, and its row in F_i is
///
/// `F_i\[k\] = [ μ cos(π/m), −cos φ_k, −sin φ_k ]`, so F_i λ_i ≥ 0 ⇔ d_k·(f_t, f_o) ≤ μ cos(π/m) f_n.
///
/// Each row has a unit tangential part, so F_i λ_i is the distance (in force units, measured
/// tangentially) of λ_i from each facet and η in Eq. 15 is the smallest such distance. Inscribed
/// means conservative: every admitted λ_i obeys Coulomb's law. The default m = 4 gives
/// |f_t| + |f_o| ≤ μ f_n (rows scaled by 1/√2). The paper sizes F_i as 3×3 (m = 3); m = 3 is
/// allowed here but is not symmetric about t̂.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrictionPyramid {
    facets: usize,
}

impl FrictionPyramid {
    /// Fewest facets accepted.
    pub const MIN_FACETS: usize = 3;
    /// Most facets accepted.
    pub const MAX_FACETS: usize = 32;

    /// An m-facet inscribed pyramid, 3 ≤ m ≤ 32.
    pub fn new(facets: usize) -> Result<Self, GraspError> {
        if (Self::MIN_FACETS..=Self::MAX_FACETS).contains(&facets) {
            Ok(Self { facets })
        } else {
            Err(GraspError::InvalidFacetCount {
                got: facets,
                min: Self::MIN_FACETS,
                max: Self::MAX_FACETS,
            })
        }
    }

    /// Number of facets m (rows of F_i).
    pub fn facets(&self) -> usize {
        self.facets
    }

    /// Row k of F_i for friction coefficient μ.
    pub fn row(&self, k: usize, mu: f64) -> Vector3<f64> {
        let m = self.facets as f64;
        let phi = (2 * k + 1) as f64 * PI / m;
        Vector3::new(mu * (PI / m).cos(), -phi.cos(), -phi.sin())
    }

    /// The m×3 block F_i.
    pub fn block(&self, mu: f64) -> DMatrix<f64> {
        let mut f = DMatrix::zeros(self.facets, 3);
        for k in 0..self.facets {
            f.row_mut(k).copy_from(&self.row(k, mu).transpose());
        }
        f
    }

    /// The largest η any grasp can reach with e λ ≤ n_f: μ cos(π/m), attained when every
    /// contact pushes purely along its normal with f_n = 1 (the facet rows average to
    /// [μ cos(π/m), 0, 0], so min_k F_i\[k\]λ_i ≤ μ cos(π/m) f_n,i).
    pub fn margin_bound(&self, mu: f64) -> f64 {
        mu * (PI / self.facets as f64).cos()
    }
}

impl Default for FrictionPyramid {
    fn default() -> Self {
        Self { facets: 4 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effective_friction_subtracts_normal_error() {
        let f = Friction::new(0.8, TABLE_IV_NORMAL_ERROR_DEG.to_radians()).unwrap();
        assert!((f.mu() - (0.8 - 5.70f64.to_radians().tan())).abs() < 1e-15);
    }

    #[test]
    fn rejects_non_positive_friction() {
        assert!(matches!(
            Friction::new(0.05, 0.1),
            Err(GraspError::NonPositiveFriction { .. })
        ));
        assert!(matches!(
            Friction::exact(0.0),
            Err(GraspError::NonPositiveFriction { .. })
        ));
        assert!(matches!(
            Friction::exact(-1.0),
            Err(GraspError::NonPositiveFriction { .. })
        ));
        assert!(matches!(
            Friction::new(0.5, -0.1),
            Err(GraspError::InvalidNormalError(_))
        ));
        assert!(matches!(
            Friction::exact(f64::NAN),
            Err(GraspError::NonFinite { .. })
        ));
        assert!(FrictionPyramid::new(2).is_err());
        assert!(FrictionPyramid::new(33).is_err());
    }

    #[test]
    fn pyramid_vertices_lie_on_the_coulomb_cone() {
        let mu = 0.7;
        for m in [3, 4, 6, 8] {
            let p = FrictionPyramid::new(m).unwrap();
            for j in 0..m {
                let th = 2.0 * PI * j as f64 / m as f64;
                let v = Vector3::new(1.0, mu * th.cos(), mu * th.sin());
                let slacks: Vec<f64> = (0..m).map(|k| p.row(k, mu).dot(&v)).collect();
                // a vertex lies on exactly two facets and inside the others
                assert!(slacks.iter().all(|s| *s > -1e-12));
                assert_eq!(slacks.iter().filter(|s| s.abs() < 1e-12).count(), 2);
            }
            // a force just outside the Coulomb cone between two vertices is rejected
            let th = PI / m as f64;
            let v = Vector3::new(1.0, mu * th.cos(), mu * th.sin());
            assert!(p.row(0, mu).dot(&v) < 0.0);
        }
    }

    #[test]
    fn four_facet_pyramid_is_the_l1_ball() {
        let p = FrictionPyramid::default();
        let f = p.block(0.5) * 2f64.sqrt();
        let expect = DMatrix::from_row_slice(
            4,
            3,
            &[
                0.5, -1.0, -1.0, 0.5, 1.0, -1.0, 0.5, 1.0, 1.0, 0.5, -1.0, 1.0,
            ],
        );
        assert!((f - expect).norm() < 1e-12);
    }
}
