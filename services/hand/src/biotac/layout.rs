//! Where the 19 synthetic electrodes sit on the fingertip capsule (fingertip frame).

use nalgebra::{Unit, Vector3};

use crate::model::FingertipCapsule;

/// Electrodes per fingertip (the BioTac's count).
pub const ELECTRODE_COUNT: usize = 19;

/// One electrode: a point on the capsule surface and the outward surface normal there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Electrode {
    /// The point on the capsule surface (fingertip frame, m).
    pub position: Vector3<f64>,
    /// The outward surface normal there.
    pub normal: Unit<Vector3<f64>>,
}

/// The 19 electrodes of one fingertip.
#[derive(Debug, Clone, PartialEq)]
pub struct ElectrodeLayout {
    /// The electrodes, in the sensor's order.
    pub electrodes: [Electrode; ELECTRODE_COUNT],
}

impl ElectrodeLayout {
    /// Approximation of the BioTac layout on a capsule along `capsule.axis`, palmar side `palmar`
    /// (a direction roughly perpendicular to the axis; the Allegro fingers flex towards +x of the
    /// fingertip frame). 12 electrodes in three rows of four on the cylindrical pad (azimuth
    /// ±22.5°, ±67.5° from the palmar direction, at −0.7, 0, +0.7 of the half length), six on a
    /// ring around the distal cap (polar angle 50°, azimuth −75°…75°) and one at the apex.
    pub fn on_capsule(capsule: &FingertipCapsule, palmar: &Vector3<f64>) -> ElectrodeLayout {
        let axis = capsule.axis.into_inner();
        let mut u = palmar - axis * axis.dot(palmar);
        if u.norm() < 1e-9 {
            u = axis.cross(&Vector3::x());
            if u.norm() < 1e-9 {
                u = axis.cross(&Vector3::y());
            }
        }
        let u = u.normalize();
        let v = axis.cross(&u);
        let on = |normal: Vector3<f64>, along: f64| Electrode {
            position: capsule.center + axis * along + normal * capsule.radius,
            normal: Unit::new_normalize(normal),
        };
        let mut electrodes = [on(axis, capsule.half_length); ELECTRODE_COUNT];
        let mut k = 0;
        for row in [-0.7, 0.0, 0.7] {
            for az_deg in [-67.5f64, -22.5, 22.5, 67.5] {
                let az = az_deg.to_radians();
                electrodes[k] = on(u * az.cos() + v * az.sin(), row * capsule.half_length);
                k += 1;
            }
        }
        let polar = 50f64.to_radians();
        for az_deg in [-75f64, -45.0, -15.0, 15.0, 45.0, 75.0] {
            let az = az_deg.to_radians();
            let radial = u * az.cos() + v * az.sin();
            electrodes[k] = on(
                radial * polar.sin() + axis * polar.cos(),
                capsule.half_length,
            );
            k += 1;
        }
        // electrodes[18] stays at the apex.
        ElectrodeLayout { electrodes }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn electrodes_lie_on_the_capsule_surface_and_are_distinct() {
        let capsule = FingertipCapsule {
            center: Vector3::new(0.0, 0.0, 0.019),
            axis: Vector3::z_axis(),
            radius: 0.012,
            half_length: 0.01,
        };
        let layout = ElectrodeLayout::on_capsule(&capsule, &Vector3::x());
        for (i, e) in layout.electrodes.iter().enumerate() {
            // distance from the capsule segment equals the radius
            let rel = e.position - capsule.center;
            let s = rel.z.clamp(-capsule.half_length, capsule.half_length);
            let d = (rel - Vector3::new(0.0, 0.0, s)).norm();
            assert!(
                (d - capsule.radius).abs() < 1e-12,
                "electrode {i} off the surface: {d}"
            );
            assert!(e.normal.x > -1e-12, "electrode {i} not on the palmar half");
            for f in &layout.electrodes[..i] {
                assert!((f.position - e.position).norm() > 1e-3);
            }
        }
    }
}
