//! Where each finger's attractors start while its contact lasts: x⁽¹⁾ of Eq. 16, "the contact
//! position", held fixed from the force-closure plan in which the finger first appeared.
//!
//! Re-anchoring x⁽¹⁾ at the current fingertip on every re-solve (the tactile rate) would turn
//! the tangential part of the offset K_x⁻¹ R_i λ_i into a steady drift: each plan would ask for
//! a few more millimetres along the surface from wherever the finger had got to, and friction
//! drags the object along (measured in the cuboid demo: the object slid ≈ 1.7 mm/s out of the
//! hand). Anchored, the offset is a fixed displacement the finger presses towards.

use nalgebra::Vector3;

/// A fingertip further than this from its anchor (m) is re-anchored where it is: the object
/// (or the finger on it) has moved, e.g. rolled by a task, and the old anchor no longer lies
/// on the contact.
pub const ANCHOR_SLIP: f64 = 0.005;

/// Per hand finger (model order), the anchor of its current contact.
#[derive(Debug, Default, Clone)]
#[doc(alias = "Eq. 16")]
pub struct Anchors([Option<Vector3<f64>>; 4]);

impl Anchors {
    /// x⁽¹⁾ for finger `finger` whose fingertip is at `tip`: its anchor, set now if it had none
    /// or if the fingertip slipped more than [`ANCHOR_SLIP`] from it.
    pub fn anchor(&mut self, finger: usize, tip: Vector3<f64>) -> Vector3<f64> {
        let slot = &mut self.0[finger];
        match slot {
            Some(a) if (tip - *a).norm() <= ANCHOR_SLIP => *a,
            _ => {
                *slot = Some(tip);
                tip
            }
        }
    }

    /// Forgets the anchors of fingers not in `in_plan` (their contact ended).
    pub fn keep_only(&mut self, in_plan: &[usize]) {
        for (f, slot) in self.0.iter_mut().enumerate() {
            if !in_plan.contains(&f) {
                *slot = None;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anchor_holds_until_the_fingertip_slips_or_the_contact_ends() {
        let mut a = Anchors::default();
        let p = Vector3::new(0.05, 0.0, 0.07);
        assert_eq!(a.anchor(1, p), p);
        let nudged = p + Vector3::new(0.002, 0.0, 0.0);
        assert_eq!(a.anchor(1, nudged), p, "held within the slip distance");
        let moved = p + Vector3::new(0.006, 0.0, 0.0);
        assert_eq!(a.anchor(1, moved), moved, "re-anchored past it");
        a.keep_only(&[0, 3]);
        assert_eq!(a.anchor(1, p), p, "a new contact starts a new anchor");
    }
}
