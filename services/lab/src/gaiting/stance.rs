//! Static stance of the object on the fingertips that stay while another finger re-positions.
//!
//! When the only finger opposing the others lifts (the thumb, in the cuboid's rolling), the
//! object rests on the remaining contacts of its lower face, pressed onto them by gravity. It
//! stays only if its centre, seen along gravity, lies inside their support polygon; otherwise
//! it tips over the polygon's edge while the finger is away. The paper's demonstrations never
//! show this (a person's hand holds the object), and the sim's teacher moves the object
//! kinematically, so a plan learned from either cannot carry it: it is the executor's own check.

use nalgebra::{Unit, Vector2, Vector3};

/// Two unit vectors spanning the plane normal to `g`.
fn plane_basis(g: &Unit<Vector3<f64>>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if g.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = g.cross(&helper).normalize();
    let e2 = g.cross(&e1);
    (e1, e2)
}

/// Counter-clockwise convex hull (Andrew's monotone chain) of planar points.
fn convex_hull(mut p: Vec<Vector2<f64>>) -> Vec<Vector2<f64>> {
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup_by(|a, b| (*a - *b).norm() < 1e-12);
    if p.len() < 3 {
        return p;
    }
    // Each half-chain keeps only left turns; the last point of each is the other's first.
    let chain = |points: &mut dyn Iterator<Item = &Vector2<f64>>| {
        let mut c: Vec<Vector2<f64>> = Vec::new();
        for q in points {
            while let [.., o, a] = c[..] {
                if (a.x - o.x) * (q.y - o.y) - (a.y - o.y) * (q.x - o.x) > 1e-15 {
                    break;
                }
                c.pop();
            }
            c.push(*q);
        }
        c.pop();
        c
    };
    let mut hull = chain(&mut p.iter());
    hull.extend(chain(&mut p.iter().rev()));
    hull
}

/// Distance from `c` to the segment a–b.
fn segment_distance(c: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    let e = b - a;
    let t = if e.norm_squared() > 0.0 {
        ((c - a).dot(&e) / e.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (c - (a + e * t)).norm()
}

/// How far (m) the projection of `centre` along gravity `g` lies inside the convex hull of
/// the projections of `support`: positive inside (its distance to the nearest edge), negative
/// outside (minus its distance to the hull). With fewer than three non-collinear points the
/// hull has no inside and the margin is at most 0.
pub fn stance_margin(
    centre: &Vector3<f64>,
    support: &[Vector3<f64>],
    g: &Unit<Vector3<f64>>,
) -> f64 {
    let (e1, e2) = plane_basis(g);
    let flat = |p: &Vector3<f64>| Vector2::new(p.dot(&e1), p.dot(&e2));
    let c = flat(centre);
    let hull = convex_hull(support.iter().map(flat).collect());
    match hull.len() {
        0 => f64::NEG_INFINITY,
        1 => -(c - hull[0]).norm(),
        2 => -segment_distance(&c, &hull[0], &hull[1]),
        n => {
            let mut inside = f64::INFINITY;
            let mut outside = f64::INFINITY;
            let mut is_inside = true;
            for k in 0..n {
                let (a, b) = (hull[k], hull[(k + 1) % n]);
                let e = (b - a).normalize();
                // Counter-clockwise: the inside is to the left of every edge.
                let left = e.x * (c.y - a.y) - e.y * (c.x - a.x);
                inside = inside.min(left);
                if left < 0.0 {
                    is_inside = false;
                }
                outside = outside.min(segment_distance(&c, &a, &b));
            }
            if is_inside { inside } else { -outside }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn down() -> Unit<Vector3<f64>> {
        Vector3::z_axis()
    }

    /// The cuboid's three fingertips of the README run when the thumb lifted after rolling
    /// I (palm frame, mm → m): index, middle, ring; the centre at (65.0, −1.0) mm.
    fn after_roll() -> [Vector3<f64>; 3] {
        [
            Vector3::new(0.0505, -0.0314, 0.07),
            Vector3::new(0.0530, -0.0082, 0.07),
            Vector3::new(0.0686, 0.0355, 0.07),
        ]
    }

    #[test]
    fn a_centre_beyond_the_index_ring_line_is_outside() {
        let m = stance_margin(&Vector3::new(0.065, -0.001, 0.046), &after_roll(), &down());
        assert!(m < -0.005 && m > -0.007, "{m}");
    }

    #[test]
    fn a_middle_placed_beyond_the_centre_brings_it_inside() {
        let mut tips = after_roll();
        tips[1] = Vector3::new(0.078, -0.006, 0.07);
        let m = stance_margin(&Vector3::new(0.065, -0.001, 0.046), &tips, &down());
        assert!(m > 0.004, "{m}");
    }

    #[test]
    fn the_margin_is_the_distance_to_the_nearest_edge_inside_and_to_the_hull_outside() {
        let square = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.02, 0.0, 0.0),
            Vector3::new(0.02, 0.02, 0.0),
            Vector3::new(0.0, 0.02, 0.0),
            Vector3::new(0.01, 0.01, 0.0), // inside, not a vertex
        ];
        let near = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(near(
            stance_margin(&Vector3::new(0.01, 0.004, 0.3), &square, &down()),
            0.004
        ));
        assert!(near(
            stance_margin(&Vector3::new(0.025, 0.01, 0.0), &square, &down()),
            -0.005
        ));
        assert!(near(
            stance_margin(&Vector3::new(0.023, 0.024, 0.0), &square, &down()),
            -0.005
        ));
        // Seen along another gravity the same points are a segment: no inside.
        assert!(stance_margin(&Vector3::new(0.01, 0.01, 0.0), &square, &Vector3::x_axis()) <= 0.0);
        assert!(stance_margin(&Vector3::zeros(), &[], &down()).is_infinite());
    }
}
