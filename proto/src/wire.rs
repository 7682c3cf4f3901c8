//! The one wire layer: conversions between the messages' small types (`Vec3`, `Quat`,
//! `Finger`) and what the libraries compute with. Plain arrays always; nalgebra vectors and
//! unit quaternions and the hand model's `Finger` with the `model` feature. Conversions *to*
//! the wire cannot fail; conversions *from* it check what a peer may get wrong (non-finite
//! numbers, a zero quaternion, an unspecified or unknown finger) and return `None`.

use crate::v1::{Finger, Quat, Vec3};

impl From<[f64; 3]> for Vec3 {
    fn from(v: [f64; 3]) -> Self {
        Vec3 {
            x: v[0],
            y: v[1],
            z: v[2],
        }
    }
}

impl Vec3 {
    /// The components, if all are finite.
    pub fn finite(&self) -> Option<[f64; 3]> {
        let v = [self.x, self.y, self.z];
        v.iter().all(|c| c.is_finite()).then_some(v)
    }
}

impl Finger {
    /// The finger a message's `i32` field names; unspecified and unknown values are `None`.
    pub fn named(value: i32) -> Option<Finger> {
        match Finger::try_from(value) {
            Ok(Finger::Unspecified) | Err(_) => None,
            Ok(f) => Some(f),
        }
    }
}

impl Quat {
    /// The identity rotation.
    pub const IDENTITY: Quat = Quat {
        w: 1.0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };

    /// Scaled to unit norm, if every component is finite and the norm not (near) zero.
    pub fn normalized(&self) -> Option<Quat> {
        let c = [self.w, self.x, self.y, self.z];
        let n = c.iter().map(|v| v * v).sum::<f64>().sqrt();
        (n.is_finite() && n > 1e-9).then(|| Quat {
            w: self.w / n,
            x: self.x / n,
            y: self.y / n,
            z: self.z / n,
        })
    }
}

#[cfg(feature = "model")]
mod model {
    use super::*;
    use handsync_hand::Finger as HandFinger;
    use nalgebra::{Quaternion, UnitQuaternion, UnitVector3, Vector3};

    impl From<&Vector3<f64>> for Vec3 {
        fn from(v: &Vector3<f64>) -> Self {
            Vec3 {
                x: v.x,
                y: v.y,
                z: v.z,
            }
        }
    }

    impl From<Vector3<f64>> for Vec3 {
        fn from(v: Vector3<f64>) -> Self {
            Vec3::from(&v)
        }
    }

    impl From<&UnitVector3<f64>> for Vec3 {
        fn from(v: &UnitVector3<f64>) -> Self {
            Vec3::from(v.as_ref())
        }
    }

    impl From<&UnitQuaternion<f64>> for Quat {
        fn from(q: &UnitQuaternion<f64>) -> Self {
            Quat {
                w: q.w,
                x: q.i,
                y: q.j,
                z: q.k,
            }
        }
    }

    impl Vec3 {
        /// As a nalgebra vector, if finite.
        pub fn vector(&self) -> Option<Vector3<f64>> {
            self.finite().map(Vector3::from)
        }
    }

    impl Quat {
        /// As a unit quaternion (normalised), if finite and not (near) zero.
        pub fn unit(&self) -> Option<UnitQuaternion<f64>> {
            let q = Quaternion::new(self.w, self.x, self.y, self.z);
            let n = q.norm();
            (n.is_finite() && n > 1e-9).then(|| UnitQuaternion::from_quaternion(q))
        }
    }

    impl From<HandFinger> for Finger {
        fn from(f: HandFinger) -> Self {
            match f {
                HandFinger::Index => Finger::Index,
                HandFinger::Middle => Finger::Middle,
                HandFinger::Ring => Finger::Ring,
                HandFinger::Thumb => Finger::Thumb,
            }
        }
    }

    impl Finger {
        /// The hand model's finger (`None` for `FINGER_UNSPECIFIED`).
        pub fn hand(self) -> Option<HandFinger> {
            match self {
                Finger::Index => Some(HandFinger::Index),
                Finger::Middle => Some(HandFinger::Middle),
                Finger::Ring => Some(HandFinger::Ring),
                Finger::Thumb => Some(HandFinger::Thumb),
                Finger::Unspecified => None,
            }
        }

        /// The hand model's finger a message's `i32` field names (`None`: unspecified or
        /// unknown).
        pub fn hand_of(value: i32) -> Option<HandFinger> {
            Finger::named(value)?.hand()
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn fingers_round_trip_and_bad_values_are_none() {
            for f in HandFinger::ALL {
                assert_eq!(Finger::from(f).hand(), Some(f));
                assert_eq!(Finger::hand_of(Finger::from(f) as i32), Some(f));
            }
            assert_eq!(Finger::hand_of(0), None);
            assert_eq!(Finger::hand_of(99), None);
        }

        #[test]
        fn vectors_and_quaternions_round_trip_and_bad_values_are_none() {
            let v = Vector3::new(0.1, -2.0, 3.5);
            assert_eq!(Vec3::from(&v).vector(), Some(v));
            assert_eq!(Vec3::from([f64::NAN, 0.0, 0.0]).vector(), None);
            let q = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
            let back = Quat::from(&q).unit().unwrap();
            assert!(back.angle_to(&q) < 1e-12);
            let half = Quat {
                w: 0.5,
                ..Quat::IDENTITY
            };
            assert_eq!(half.unit(), Some(UnitQuaternion::identity()), "normalised");
            assert_eq!(
                Quat {
                    w: 0.0,
                    ..Quat::IDENTITY
                }
                .unit(),
                None
            );
            assert_eq!(
                Quat {
                    w: f64::INFINITY,
                    ..Quat::IDENTITY
                }
                .unit(),
                None
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_and_named_fingers() {
        assert_eq!(Vec3::from([1.0, 2.0, 3.0]).finite(), Some([1.0, 2.0, 3.0]));
        assert_eq!(Vec3::from([1.0, f64::INFINITY, 3.0]).finite(), None);
        assert_eq!(Finger::named(Finger::Thumb as i32), Some(Finger::Thumb));
        assert_eq!(Finger::named(0), None);
        assert_eq!(Finger::named(-3), None);
    }

    #[test]
    fn quaternions_are_normalised_or_refused() {
        let q = Quat {
            w: 2.0,
            x: 0.0,
            y: 0.0,
            z: 0.0,
        };
        assert_eq!(q.normalized(), Some(Quat::IDENTITY));
        let zero = Quat { w: 0.0, ..q };
        assert_eq!(zero.normalized(), None);
        let nan = Quat { x: f64::NAN, ..q };
        assert_eq!(nan.normalized(), None);
    }
}
