//! Grasp matrix G for hard-finger contacts through the virtual frame (Section VI-A4).

use nalgebra::{Matrix3, Matrix6x3, Vector3};

use crate::contact_frame::ContactFrame;
use crate::virtual_frame::VirtualFrame;

/// Rows of the spatial block kept for planar motion: f_x, f_y, m_z.
pub(crate) const PLANAR_ROWS: [usize; 3] = [0, 1, 5];

/// \[v\]_×, the cross-product matrix: \[v\]_× w = v × w.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Spatial grasp-matrix block G_i ∈ R^{6×3} of one hard-finger contact, through the virtual
/// frame (Section VI-A4).
///
/// Construction. Contact i has position p_i, frame R_i = [n̂_i t̂_i ô_i] and force
/// λ_i = [f_n, f_t, f_o] in that frame; the object has centre of mass c; the virtual frame
/// ([`crate::VirtualFrame`]) has rotation R_v. Hard finger: the contact transmits a force only,
/// f_i = R_i λ_i (hand frame). Its wrench on the object about c is [f_i; (p_i − c) × f_i].
/// Projected onto the virtual-frame axes ("first projects the contact wrenches onto a virtual
/// frame \[47\], then maps them to the net wrench on the object"):
///
/// `G_i = [ R_vᵀ R_i ; R_vᵀ \[p_i − c\]_× R_i ]  ∈ R^{6×3}`,  G = [G_1 … G_{n_f}].
///
/// Planar motion (the paper's Eq. 15): the object moves in the virtual frame's x_v-y_v plane,
/// ζ_o = [x_o, y_o, θ_z]; the wrench has the 3 components (f_x, f_y, m_z) in virtual axes, so
/// the planar G_i ∈ R^{3×3} is rows (0, 1, 5) of the block above. Out-of-plane force and the
/// moments about x_v, y_v are taken by whatever constrains the motion to the plane.
///
/// Neither the moment reference point nor R_v changes the solution set of Gλ = 0 (both act by
/// an invertible map on the 6-D wrench; in the planar case m_z at equilibrium does not depend
/// on the reference point because f_x = f_y = 0); they fix the coordinates in which G is
/// published and in which ζ̇_o^d of Eq. 17 is given.
pub fn grasp_matrix_block(
    contact: &ContactFrame,
    virtual_frame: &VirtualFrame,
    com: &Vector3<f64>,
) -> Matrix6x3<f64> {
    let rv_t = virtual_frame.rotation().transpose();
    let r = contact.rotation();
    let force = rv_t * r;
    let moment = rv_t * skew(&(contact.position() - com)) * r;
    let mut g = Matrix6x3::zeros();
    g.fixed_view_mut::<3, 3>(0, 0).copy_from(&force);
    g.fixed_view_mut::<3, 3>(3, 0).copy_from(&moment);
    g
}

/// Planar block G_i ∈ R^{3×3}: rows (f_x, f_y, m_z) of [`grasp_matrix_block`].
pub fn planar_grasp_matrix_block(
    contact: &ContactFrame,
    virtual_frame: &VirtualFrame,
    com: &Vector3<f64>,
) -> Matrix3<f64> {
    let g = grasp_matrix_block(contact, virtual_frame, com);
    let mut p = Matrix3::zeros();
    for (row, &src) in PLANAR_ROWS.iter().enumerate() {
        p.row_mut(row).copy_from(&g.row(src));
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_maps_force_to_wrench_about_com() {
        let c =
            ContactFrame::from_normal(Vector3::new(0.0, 1.0, 0.0), Vector3::new(0.0, -1.0, 0.0))
                .unwrap();
        let vf = VirtualFrame::with_plane_normal(
            &[c.position(), Vector3::new(0.0, -1.0, 0.0)],
            Vector3::z(),
        )
        .unwrap();
        let com = Vector3::new(0.5, 0.0, 0.0);
        let lambda = Vector3::new(2.0, 0.3, -0.1);
        let f = c.rotation() * lambda;
        let m = (c.position() - com).cross(&f);
        let w = vf.rotation().transpose() * f;
        let wm = vf.rotation().transpose() * m;
        let g = grasp_matrix_block(&c, &vf, &com) * lambda;
        assert!((g.fixed_rows::<3>(0) - w).norm() < 1e-12);
        assert!((g.fixed_rows::<3>(3) - wm).norm() < 1e-12);
        let gp = planar_grasp_matrix_block(&c, &vf, &com) * lambda;
        assert!((gp - Vector3::new(w.x, w.y, wm.z)).norm() < 1e-12);
    }
}
