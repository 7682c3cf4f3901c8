//! Attractors of DS (9) from the contact forces (Section VI-B).

use nalgebra::{Matrix3, Vector3};

use crate::contact_frame::ContactFrame;
use crate::error::{GraspError, check_finite, check_positive};
use crate::problem::GraspProblem;

/// Finger-object stiffness K_x (N/m, hand frame), symmetric positive definite. Stores K_x⁻¹.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stiffness {
    stiffness: Matrix3<f64>,
    compliance: Matrix3<f64>,
}

impl Stiffness {
    /// K_x from a full matrix; rejects NaN/inf, asymmetry and non-positive-definiteness.
    pub fn new(k: Matrix3<f64>) -> Result<Self, GraspError> {
        check_finite(k.as_slice(), || "stiffness K_x".into())?;
        let scale = k.norm().max(f64::MIN_POSITIVE);
        if (k - k.transpose()).norm() > 1e-9 * scale {
            return Err(GraspError::StiffnessNotPositiveDefinite);
        }
        let chol = k
            .cholesky()
            .ok_or(GraspError::StiffnessNotPositiveDefinite)?;
        let compliance = chol.inverse();
        check_finite(compliance.as_slice(), || "compliance K_x^-1".into())?;
        Ok(Self {
            stiffness: k,
            compliance,
        })
    }

    /// K_x = k I.
    pub fn isotropic(k: f64) -> Result<Self, GraspError> {
        check_positive(k, "stiffness k")?;
        Self::new(Matrix3::identity() * k)
    }

    /// K_x.
    pub fn matrix(&self) -> &Matrix3<f64> {
        &self.stiffness
    }

    /// K_x⁻¹.
    pub fn compliance(&self) -> &Matrix3<f64> {
        &self.compliance
    }
}

/// Desired object velocity ζ̇_o^d in virtual-frame axes, about the object's centre of mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectTwist {
    /// ζ̇_o = [ẋ_o, ẏ_o, θ̇_z] in the plane of motion (x_v, y_v, about z_v).
    Planar(Vector3<f64>),
    /// ζ̇_o = [v; ω].
    Spatial {
        /// Linear velocity v.
        linear: Vector3<f64>,
        /// Angular velocity ω.
        angular: Vector3<f64>,
    },
}

impl ObjectTwist {
    fn linear_angular(&self) -> (Vector3<f64>, Vector3<f64>) {
        match *self {
            Self::Planar(z) => (Vector3::new(z.x, z.y, 0.0), Vector3::new(0.0, 0.0, z.z)),
            Self::Spatial { linear, angular } => (linear, angular),
        }
    }
}

/// Eq. 16: x_i^(2) = K_x⁻¹ G_i λ_i + x_i^(1), read as K_x⁻¹ R_i λ_i + p_i; the grasp attractor
/// of DS (9) (Section VI-B1).
///
/// Reading of G_i in Eq. 16 and Eq. 17. λ_i ∈ R³ is a force in contact frame {C_i}; x^(1), x^(2)
/// are fingertip positions in the hand frame {N}. With the spatial grasp-matrix block
/// G_i = [R_vᵀ R_i ; R_vᵀ \[p_i − c\]_× R_i] ([`crate::grasp_matrix_block`]):
///
/// - Eq. 16, x_i^(2) = K_x⁻¹ G_i λ_i + x_i^(1): the 3-D quantity added to a position is the
///   force part of G_i λ_i (its first three rows, R_vᵀ R_i λ_i) rotated back into the hand
///   frame, i.e. f_i = R_i λ_i, the contact force in the hand frame. K_x (3×3, symmetric
///   positive definite, hand frame) turns it into the fingertip's offset into the object.
/// - Eq. 17, x_i^(2) = G_iᵀ ζ̇_o^d δ + K_x⁻¹ G_i λ_i + x_i^(1): with ζ̇_o^d = [v; ω] the desired
///   object twist about the centre of mass c in virtual-frame axes, G_iᵀ ζ̇_o^d =
///   R_iᵀ (R_v v + (R_v ω) × (p_i − c)) is the velocity of the object point at contact i in
///   {C_i}; rotated into the hand frame (R_i ·) and multiplied by the time step δ it is the
///   contact displacement R_v v δ + (R_v ω δ) × (p_i − c). For planar motion
///   ζ̇_o^d = [ẋ_o, ẏ_o, θ̇_z] embeds as v = (ẋ_o, ẏ_o, 0), ω = (0, 0, θ̇_z), matching the
///   planar G_i = rows (f_x, f_y, m_z) of the block.
#[doc(alias = "Eq. 16")]
pub fn grasp_attractor(
    contact: &ContactFrame,
    lambda_i: &Vector3<f64>,
    k_x: &Stiffness,
) -> Result<Vector3<f64>, GraspError> {
    check_finite(lambda_i.as_slice(), || "contact force lambda_i".into())?;
    Ok(k_x.compliance() * (contact.rotation() * lambda_i) + contact.position())
}

/// Eq. 17: x_i^(2) = G_iᵀ ζ̇_o^d δ + K_x⁻¹ G_i λ_i + x_i^(1) for contact `i` of `problem`, with
/// the displacement term read as R_v v δ + (R_v ω δ) × (p_i − c) (see [`grasp_attractor`] for the reading of G_i). δ > 0.
#[doc(alias = "Eq. 17")]
pub fn manipulation_attractor(
    problem: &GraspProblem,
    i: usize,
    lambda_i: &Vector3<f64>,
    k_x: &Stiffness,
    object_velocity: &ObjectTwist,
    delta: f64,
) -> Result<Vector3<f64>, GraspError> {
    let contact = problem
        .contacts()
        .get(i)
        .ok_or(GraspError::ContactIndexOutOfRange {
            index: i,
            count: problem.n_contacts(),
        })?;
    check_positive(delta, "time step delta")?;
    let (v, w) = object_velocity.linear_angular();
    check_finite(v.as_slice(), || "object linear velocity".into())?;
    check_finite(w.as_slice(), || "object angular velocity".into())?;
    let rv = problem.virtual_frame().rotation();
    let displacement = (rv * v + (rv * w).cross(&(contact.position() - problem.com()))) * delta;
    Ok(displacement + grasp_attractor(contact, lambda_i, k_x)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::Friction;
    use nalgebra::Vector6;

    fn problem() -> GraspProblem {
        let cs = vec![
            ContactFrame::from_normal(Vector3::new(0.03, 0.0, 0.0), Vector3::new(-1.0, 0.1, 0.2))
                .unwrap(),
            ContactFrame::from_normal(
                Vector3::new(-0.02, 0.02, 0.01),
                Vector3::new(1.0, -0.8, 0.0),
            )
            .unwrap(),
            ContactFrame::from_normal(
                Vector3::new(-0.02, -0.02, -0.01),
                Vector3::new(1.0, 1.0, 0.1),
            )
            .unwrap(),
        ];
        GraspProblem::spatial(
            cs,
            Vector3::new(0.001, 0.0, 0.002),
            Friction::exact(0.6).unwrap(),
        )
        .build()
        .unwrap()
    }

    #[test]
    fn eq17_displacement_is_rotated_grasp_matrix_transpose_times_twist() {
        let p = problem();
        let k = Stiffness::isotropic(200.0).unwrap();
        let lambda = Vector3::new(1.0, 0.1, -0.2);
        let (v, w) = (
            Vector3::new(0.01, -0.02, 0.005),
            Vector3::new(0.3, -0.1, 0.7),
        );
        let twist = ObjectTwist::Spatial {
            linear: v,
            angular: w,
        };
        let delta = 0.002;
        for i in 0..3 {
            let g = p.grasp_matrix_block(i).unwrap();
            let zeta = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
            let expect = p.contacts()[i].rotation() * (g.transpose() * zeta) * delta
                + grasp_attractor(&p.contacts()[i], &lambda, &k).unwrap();
            let got = manipulation_attractor(&p, i, &lambda, &k, &twist, delta).unwrap();
            assert!((got - expect).norm() < 1e-14);
        }
    }

    #[test]
    fn eq16_offsets_along_the_contact_force() {
        let p = problem();
        let k = Stiffness::isotropic(100.0).unwrap();
        let c = &p.contacts()[0];
        let x2 = grasp_attractor(c, &Vector3::new(2.0, 0.0, 0.0), &k).unwrap();
        assert!((x2 - (c.position() + c.normal() * 0.02)).norm() < 1e-15);
    }

    #[test]
    fn rejects_bad_parameters() {
        let p = problem();
        let k = Stiffness::isotropic(100.0).unwrap();
        let l = Vector3::new(1.0, 0.0, 0.0);
        let tw = ObjectTwist::Planar(Vector3::new(0.0, 0.0, 1.0));
        assert!(Stiffness::isotropic(0.0).is_err());
        assert!(Stiffness::new(Matrix3::new(1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0)).is_err());
        assert!(Stiffness::new(Matrix3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)).is_err());
        assert!(manipulation_attractor(&p, 0, &l, &k, &tw, 0.0).is_err());
        assert!(manipulation_attractor(&p, 5, &l, &k, &tw, 0.01).is_err());
        assert!(grasp_attractor(&p.contacts()[0], &Vector3::new(f64::NAN, 0.0, 0.0), &k).is_err());
    }
}
