//! The paper's objects (Fig 10, Fig 1) as MuJoCo bodies, with their mass properties.
//!
//! Object frame: origin at the geometric centre, z along the object's axis (box long side,
//! cylinder axis, ring axis). Every number below is our choice of a plausible object of the
//! kind the paper names; the paper gives none.
//!
//! | object | geometry (m) | rigid body mass (kg) | internal mass (kg) | total (kg) |
//! |---|---|---|---|---|
//! | `cuboid` | box 0.05 × 0.05 × 0.09 | 0.100 | — | 0.100 |
//! | `baseball` | sphere r 0.0366 (regulation size) | 0.145 | — | 0.145 |
//! | `tumbler` | cylinder r 0.035, h 0.10; wall 0.045 + base 0.015 | 0.060 | rice 0.140 on 3 slides | 0.200 |
//! | `ring` | annulus r 0.030–0.045, h 0.02 (12 box segments) 0.08 + 0.06 block on the inner rim | 0.140 | — | 0.140 |
//! | `glass` | cylinder r 0.035, h 0.11; glass 0.12 + still water 0.1143 | 0.2343 | sloshing water 0.0465 (pendulum) | 0.2808 |
//!
//! Centres of mass and inertias (about the centre of mass, object axes), as computed by
//! [`ObjectKind::mass_properties`] from the closed forms in `inertia.rs` and handed to MuJoCo as
//! explicit `<inertial>` elements, so these ARE the simulated values (test
//! `mujoco_simulates_the_documented_mass_properties` reads them back from the compiled model):
//!
//! | object | rigid CoM (m) | rigid inertia diag (kg·m²) |
//! |---|---|---|
//! | `cuboid` | 0, 0, 0 | 8.83e-5, 8.83e-5, 4.17e-5 |
//! | `baseball` | 0, 0, 0 | 7.77e-5, 7.77e-5, 7.77e-5 |
//! | `tumbler` | 0, 0, −0.0125 | 9.66e-5, 9.66e-5, 6.20e-5 |
//! | `ring` | 0.01029, 0, 0 | 6.52e-5, 8.36e-5, 1.39e-4 |
//! | `glass` | 0, 0, −0.02168 | 2.87e-4, 2.87e-4, 1.78e-4 |
//!
//! Internal masses:
//! * tumbler — rice, half the volume, as a 0.14 kg mass on three orthogonal slide joints in the
//!   tumbler frame: x, y ∈ ±0.014 m (4r/3π, the centroid offset of a half-full cross-section
//!   lying on its side) and z ∈ [−0.025, 0] (from the centroid of the lower half, upright, to the
//!   centre, on its side); Coulomb friction loss μ·m·g with μ = tan 30° (rice's angle of repose ≈
//!   30°) so it stays put below that tilt and slides above it, damping 0.5 N·s/m.
//!   Measured (test `tumbler_rice_slides_to_the_low_side_…`, held 1 s, 1 ms step): lying on its
//!   side the rice settles 14.8 mm off-axis towards the floor (the 14 mm stop plus limit
//!   softness); upright it moves 0.5 mm. Limitation: lying down, real rice also spreads along
//!   the axis (its centroid moves to mid-length); this model only moves it under an axial
//!   gravity component.
//! * glass — water, half full, split with the first-mode equivalent mechanical model of liquid
//!   sloshing in an upright cylindrical tank (Abramson, NASA SP-106, 1966): with ξ = 1.841,
//!   depth h = 0.05 m, radius R = 0.032 m, the sloshing mass is m₁ = m·2·tanh(ξh/R)/(ξ(ξ²−1)h/R)
//!   = 0.289 m = 0.0465 kg on a spherical pendulum of length L = g/ω₁² with
//!   ω₁² = (gξ/R)·tanh(ξh/R), i.e. L = 0.0175 m (3.77 Hz), damping ratio 0.05; the rest
//!   (0.1143 kg) moves with the glass. The pendulum starts hanging along gravity (water at rest). Simplification: the pivot is placed so that the
//!   pendulum mass rests at the free surface.
//! * ring — the attached mass is rigid (uneven but fixed distribution); no internal joint.

mod inertia;
mod mjcf;

pub use inertia::Part;
pub(crate) use mjcf::{object_body_xml, quat as xml_quat, v3 as xml_v3};

use nalgebra::Vector3;

use crate::error::SimError;

/// Standard gravity used for the rice friction (m/s²).
pub const GRAVITY: f64 = 9.81;

/// The objects of the paper's Fig 10 (and the glass of Fig 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObjectKind {
    /// The cuboid, 0.05 × 0.05 × 0.09 m.
    Cuboid,
    /// The baseball, r 0.0366 m.
    Baseball,
    /// The tumbler, with rice inside (an internal mass).
    Tumbler,
    /// The ring.
    Ring,
    /// The glass, with water inside (an internal mass).
    Glass,
}

/// How the internal mass of an object moves relative to the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InternalJoint {
    /// Three orthogonal slides (object axes) within `[lower, upper]` per axis, with Coulomb
    /// friction loss (N) and viscous damping (N·s/m).
    Slides {
        /// Lower travel per axis (m).
        lower: Vector3<f64>,
        /// Upper travel per axis (m).
        upper: Vector3<f64>,
        /// Coulomb friction loss (N).
        frictionloss: f64,
        /// Viscous damping (N·s/m).
        damping: f64,
    },
    /// Spherical pendulum (two hinges about the object's x then y axes) of `length` hanging from
    /// `pivot` (object frame), with angular damping (N·m·s/rad).
    Pendulum {
        /// The pivot (object frame, m).
        pivot: Vector3<f64>,
        /// Its length (m).
        length: f64,
        /// Angular damping (N·m·s/rad).
        damping: f64,
    },
}

/// A mass that moves inside the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InternalMass {
    /// Mass (kg).
    pub mass: f64,
    /// Resting position of the mass (object frame).
    pub rest: Vector3<f64>,
    /// Its own (small) inertia about its centre.
    pub inertia: Vector3<f64>,
    /// How it moves.
    pub joint: InternalJoint,
}

/// Mass properties of an object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// The part that moves rigidly with the object's free joint.
    pub rigid: Part,
    /// The mass that moves inside it, if any.
    pub internal: Option<InternalMass>,
}

impl MassProperties {
    /// Rigid plus internal mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.rigid.mass + self.internal.map_or(0.0, |m| m.mass)
    }

    /// The same object `k` times as dense: every mass and inertia times `k` (centres of mass
    /// and geometry unchanged), the rice's Coulomb friction loss (μ·m·g) and the internal
    /// damping with them, so the internal mass still starts to slide at the same tilt.
    pub fn scaled(&self, k: f64) -> MassProperties {
        let part = |p: &Part| Part {
            mass: p.mass * k,
            com: p.com,
            inertia: p.inertia * k,
        };
        MassProperties {
            rigid: part(&self.rigid),
            internal: self.internal.map(|m| InternalMass {
                mass: m.mass * k,
                rest: m.rest,
                inertia: m.inertia * k,
                joint: match m.joint {
                    InternalJoint::Slides {
                        lower,
                        upper,
                        frictionloss,
                        damping,
                    } => InternalJoint::Slides {
                        lower,
                        upper,
                        frictionloss: frictionloss * k,
                        damping: damping * k,
                    },
                    InternalJoint::Pendulum {
                        pivot,
                        length,
                        damping,
                    } => InternalJoint::Pendulum {
                        pivot,
                        length,
                        damping: damping * k,
                    },
                },
            }),
        }
    }
}

impl ObjectKind {
    /// Every object.
    pub const ALL: [ObjectKind; 5] = [
        ObjectKind::Cuboid,
        ObjectKind::Baseball,
        ObjectKind::Tumbler,
        ObjectKind::Ring,
        ObjectKind::Glass,
    ];

    /// The scene name: `cuboid`, `baseball`, `tumbler`, `ring`, `glass`.
    pub fn name(self) -> &'static str {
        match self {
            ObjectKind::Cuboid => "cuboid",
            ObjectKind::Baseball => "baseball",
            ObjectKind::Tumbler => "tumbler",
            ObjectKind::Ring => "ring",
            ObjectKind::Glass => "glass",
        }
    }

    /// The object a scene name names.
    pub fn from_name(name: &str) -> Result<ObjectKind, SimError> {
        ObjectKind::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| SimError::UnknownObject(name.to_string()))
    }

    /// Radius of the object's bounding sphere about its origin (m).
    pub fn bounding_radius(self) -> f64 {
        match self {
            ObjectKind::Cuboid => Vector3::new(0.025, 0.025, 0.045).norm(),
            ObjectKind::Baseball => 0.0366,
            ObjectKind::Tumbler => Vector3::new(0.035, 0.0, 0.05).norm(),
            ObjectKind::Ring => Vector3::new(0.045, 0.0, 0.01).norm(),
            ObjectKind::Glass => Vector3::new(0.035, 0.0, 0.055).norm(),
        }
    }

    /// The mass properties tabulated in the module docs.
    pub fn mass_properties(self) -> MassProperties {
        use inertia::*;
        let zero = Vector3::zeros();
        match self {
            ObjectKind::Cuboid => MassProperties {
                rigid: solid_box(0.10, Vector3::new(0.025, 0.025, 0.045), zero),
                internal: None,
            },
            ObjectKind::Baseball => MassProperties {
                rigid: solid_sphere(0.145, 0.0366, zero),
                internal: None,
            },
            ObjectKind::Tumbler => {
                let wall = tube(0.045, 0.0335, 0.035, 0.10, zero);
                let base = thin_disc(0.015, 0.035, Vector3::new(0.0, 0.0, -0.05));
                let rice = 0.14;
                MassProperties {
                    rigid: combine(&[wall, base]),
                    internal: Some(InternalMass {
                        mass: rice,
                        rest: Vector3::new(0.0, 0.0, -0.025),
                        inertia: solid_sphere(rice, 0.02, zero).inertia,
                        joint: InternalJoint::Slides {
                            lower: Vector3::new(-0.014, -0.014, 0.0),
                            upper: Vector3::new(0.014, 0.014, 0.025),
                            frictionloss: rice * GRAVITY * 30f64.to_radians().tan(),
                            damping: 0.5,
                        },
                    }),
                }
            }
            ObjectKind::Ring => {
                let annulus = tube(0.08, 0.030, 0.045, 0.02, zero);
                let block = solid_box(
                    0.06,
                    Vector3::new(0.006, 0.01, 0.01),
                    Vector3::new(0.024, 0.0, 0.0),
                );
                MassProperties {
                    rigid: combine(&[annulus, block]),
                    internal: None,
                }
            }
            ObjectKind::Glass => {
                let (radius, depth) = (0.032, 0.05);
                let water = 1000.0 * std::f64::consts::PI * radius * radius * depth;
                let xi = 1.841f64;
                let tanh = (xi * depth / radius).tanh();
                let sloshing = water * 2.0 * tanh / (xi * (xi * xi - 1.0) * depth / radius);
                let omega2 = GRAVITY * xi / radius * tanh;
                let length = GRAVITY / omega2;
                let wall = tube(0.09, 0.032, 0.035, 0.11, zero);
                let base = thin_disc(0.03, 0.035, Vector3::new(0.0, 0.0, -0.055));
                let still = solid_cylinder(
                    water - sloshing,
                    radius,
                    depth,
                    Vector3::new(0.0, 0.0, -0.055 + depth / 2.0),
                );
                let surface = -0.055 + depth;
                let damping = 2.0 * 0.05 * sloshing * length * length * omega2.sqrt();
                MassProperties {
                    rigid: combine(&[wall, base, still]),
                    internal: Some(InternalMass {
                        mass: sloshing,
                        rest: Vector3::new(0.0, 0.0, surface),
                        inertia: solid_sphere(sloshing, 0.005, zero).inertia,
                        joint: InternalJoint::Pendulum {
                            pivot: Vector3::new(0.0, 0.0, surface + length),
                            length,
                            damping,
                        },
                    }),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaling_the_mass_keeps_the_centres_and_scales_the_rest() {
        for kind in [ObjectKind::Tumbler, ObjectKind::Glass, ObjectKind::Ring] {
            let p = kind.mass_properties();
            let q = p.scaled(1.1);
            assert!((q.total_mass() - 1.1 * p.total_mass()).abs() < 1e-12);
            assert_eq!(q.rigid.com, p.rigid.com);
            assert!((q.rigid.inertia - p.rigid.inertia * 1.1).norm() < 1e-15);
            assert_eq!(p.scaled(1.0), p);
        }
    }

    #[test]
    fn names_round_trip_and_unknown_is_an_error() {
        for k in ObjectKind::ALL {
            assert_eq!(ObjectKind::from_name(k.name()).ok(), Some(k));
        }
        assert!(matches!(
            ObjectKind::from_name("teapot"),
            Err(SimError::UnknownObject(_))
        ));
    }

    #[test]
    fn documented_totals_hold() {
        let totals: Vec<f64> = ObjectKind::ALL
            .iter()
            .map(|k| k.mass_properties().total_mass())
            .collect();
        let expected = [0.100, 0.145, 0.200, 0.140, 0.2808];
        for (t, e) in totals.iter().zip(expected) {
            assert!((t - e).abs() < 5e-4, "{totals:?}");
        }
    }
}
