//! The surface of a box (the cuboid) as the teacher touches it: the nearest surface point to
//! a point and the outward normal there.

use nalgebra::{Unit, Vector3};

/// An axis-aligned box centred at the origin of its frame (the object frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxSurface {
    /// Half extents (m).
    pub half: Vector3<f64>,
}

impl BoxSurface {
    /// The surface point nearest to `p` and the outward unit normal there, both in the box
    /// frame. Outside the box the nearest point is `p` clamped to the box (on a face, an edge
    /// or a corner) and the normal points from it to `p`; inside (or on the surface) it is the
    /// projection on the nearest face, with that face's normal.
    pub fn nearest(&self, p: &Vector3<f64>) -> (Vector3<f64>, Unit<Vector3<f64>>) {
        let clamped = Vector3::from_fn(|k, _| p[k].clamp(-self.half[k], self.half[k]));
        let out = p - clamped;
        if let Some(n) = Unit::try_new(out, 1e-12) {
            return (clamped, n);
        }
        // Inside: the face with the smallest depth.
        let (mut axis, mut depth) = (0, f64::INFINITY);
        for k in 0..3 {
            let d = self.half[k] - p[k].abs();
            if d < depth {
                (axis, depth) = (k, d);
            }
        }
        let sign = if p[axis] >= 0.0 { 1.0 } else { -1.0 };
        let mut q = *p;
        q[axis] = sign * self.half[axis];
        let mut n = Vector3::zeros();
        n[axis] = sign;
        (q, Unit::new_unchecked(n))
    }

    /// Distance from `p` to the surface (m): positive outside the box, negative inside.
    pub fn signed_distance(&self, p: &Vector3<f64>) -> f64 {
        let (q, n) = self.nearest(p);
        (p - q).dot(&n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> BoxSurface {
        BoxSurface {
            half: Vector3::new(0.025, 0.025, 0.045),
        }
    }

    #[test]
    fn a_point_over_a_face_projects_on_it() {
        let (q, n) = cube().nearest(&Vector3::new(0.01, 0.04, 0.0));
        assert!((q - Vector3::new(0.01, 0.025, 0.0)).norm() < 1e-12);
        assert!((n.into_inner() - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn a_point_beyond_an_edge_takes_the_edge_and_the_bisector() {
        let (q, n) = cube().nearest(&Vector3::new(0.035, 0.035, 0.0));
        assert!((q - Vector3::new(0.025, 0.025, 0.0)).norm() < 1e-12);
        let b = Vector3::new(1.0, 1.0, 0.0).normalize();
        assert!((n.into_inner() - b).norm() < 1e-12);
    }

    #[test]
    fn an_inside_point_goes_to_the_nearest_face() {
        let (q, n) = cube().nearest(&Vector3::new(0.0, -0.02, 0.01));
        assert!((q - Vector3::new(0.0, -0.025, 0.01)).norm() < 1e-12);
        assert!((n.into_inner() + Vector3::y()).norm() < 1e-12);
        assert!((cube().signed_distance(&Vector3::new(0.0, -0.02, 0.01)) + 0.005).abs() < 1e-12);
        assert!((cube().signed_distance(&Vector3::new(0.0, 0.04, 0.0)) - 0.015).abs() < 1e-12);
    }
}
