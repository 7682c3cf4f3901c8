//! Closed-form mass properties of the primitive parts the objects are made of, about each
//! part's own centre of mass, in the object frame's axes (all principal axes are aligned).

use nalgebra::Vector3;

/// A rigid part: mass, centre of mass (object frame) and diagonal inertia about that centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Part {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass (object frame, m).
    pub com: Vector3<f64>,
    /// Diagonal inertia about the centre of mass (kg·m²).
    pub inertia: Vector3<f64>,
}

/// Solid box of half sizes `h`.
pub fn solid_box(mass: f64, h: Vector3<f64>, com: Vector3<f64>) -> Part {
    let k = mass / 3.0;
    Part {
        mass,
        com,
        inertia: Vector3::new(
            k * (h.y * h.y + h.z * h.z),
            k * (h.x * h.x + h.z * h.z),
            k * (h.x * h.x + h.y * h.y),
        ),
    }
}

/// Solid sphere of radius `r`.
pub fn solid_sphere(mass: f64, r: f64, com: Vector3<f64>) -> Part {
    let i = 0.4 * mass * r * r;
    Part {
        mass,
        com,
        inertia: Vector3::new(i, i, i),
    }
}

/// Solid cylinder (axis z) of radius `r` and full height `h`.
pub fn solid_cylinder(mass: f64, r: f64, h: f64, com: Vector3<f64>) -> Part {
    let side = mass * (3.0 * r * r + h * h) / 12.0;
    Part {
        mass,
        com,
        inertia: Vector3::new(side, side, 0.5 * mass * r * r),
    }
}

/// Thick-walled tube (axis z), inner radius `a`, outer `b`, full height `h`.
pub fn tube(mass: f64, a: f64, b: f64, h: f64, com: Vector3<f64>) -> Part {
    let side = mass * (3.0 * (a * a + b * b) + h * h) / 12.0;
    Part {
        mass,
        com,
        inertia: Vector3::new(side, side, 0.5 * mass * (a * a + b * b)),
    }
}

/// Thin disc (axis z) of radius `r`.
pub fn thin_disc(mass: f64, r: f64, com: Vector3<f64>) -> Part {
    let side = 0.25 * mass * r * r;
    Part {
        mass,
        com,
        inertia: Vector3::new(side, side, 0.5 * mass * r * r),
    }
}

/// Sum of parts: total mass, combined centre of mass, and the diagonal of the combined inertia
/// about it (parallel-axis theorem). Exact for parts whose centres lie on a common axis or
/// plane such that no product of inertia appears, which holds for every object here (centres
/// on the z axis, or on the x axis for the ring's attached mass).
pub fn combine(parts: &[Part]) -> Part {
    let mass: f64 = parts.iter().map(|p| p.mass).sum();
    let com = parts
        .iter()
        .fold(Vector3::zeros(), |acc, p| acc + p.com * p.mass)
        / mass;
    let mut inertia = Vector3::zeros();
    for p in parts {
        let d = p.com - com;
        inertia += p.inertia
            + p.mass
                * Vector3::new(
                    d.y * d.y + d.z * d.z,
                    d.x * d.x + d.z * d.z,
                    d.x * d.x + d.y * d.y,
                );
    }
    Part { mass, com, inertia }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combining_two_halves_of_a_box_gives_the_box() {
        let h = Vector3::new(0.02, 0.03, 0.04);
        let whole = solid_box(2.0, h, Vector3::zeros());
        let half = Vector3::new(0.02, 0.03, 0.02);
        let top = solid_box(1.0, half, Vector3::new(0.0, 0.0, 0.02));
        let bottom = solid_box(1.0, half, Vector3::new(0.0, 0.0, -0.02));
        let sum = combine(&[top, bottom]);
        assert!((sum.inertia - whole.inertia).norm() < 1e-15);
        assert!(sum.com.norm() < 1e-15);
    }
}
