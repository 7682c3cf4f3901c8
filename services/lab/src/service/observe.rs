//! What the runner sees of a trial on the bus, turned into plain samples: the object's pose
//! in the hand frame (ObjectState, `frame = "palm"`) and how many fingertips touch it
//! (ground-truth ContactFrames). A message that makes no sense (wrong frame, missing pose,
//! unknown finger) is counted and dropped.

use handsync_proto::v1 as pb;

use crate::trial::PoseSample;

/// The thumb's slot in [`Observer`]'s contacts (the hand model's finger order).
const THUMB: usize = handsync_hand::Finger::Thumb.index();

/// A contact older than this (simulated s) no longer counts.
const CONTACT_FRESH_S: f64 = 0.1;

/// Latest ground-truth contact per finger, and the messages refused.
#[derive(Debug, Default)]
pub struct Observer {
    /// (in contact, simulated time) per finger (ff, mf, rf, th).
    contacts: [Option<(bool, f64)>; 4],
    /// Messages counted and dropped (they made no sense).
    pub refused: u64,
}

/// A header's SIM-clock stamp in seconds (`None` for another clock).
pub(super) fn sim_seconds(h: &Option<pb::Header>) -> Option<f64> {
    let h = h.as_ref()?;
    (h.clock == pb::Clock::Sim as i32).then_some(h.stamp_ns as f64 * 1e-9)
}

impl Observer {
    /// Takes in a ground-truth contact frame, or counts it refused (unknown finger, no SIM stamp).
    pub fn contact(&mut self, m: &pb::ContactFrame) {
        let Some(i) = pb::Finger::hand_of(m.finger).map(|f| f.index()) else {
            self.refused += 1;
            return;
        };
        let Some(t) = sim_seconds(&m.header) else {
            self.refused += 1;
            return;
        };
        self.contacts[i] = Some((m.status == pb::ContactStatus::InContact as i32, t));
    }

    /// Fingertips on the object at simulated time `t`.
    pub fn touching(&self, t: f64) -> u8 {
        (0..4).filter(|&i| self.finger_touching(i, t)).count() as u8
    }

    /// Whether finger `i` (ff, mf, rf, th) touches the object at simulated time `t`.
    fn finger_touching(&self, i: usize, t: f64) -> bool {
        matches!(self.contacts[i], Some((true, at)) if (t - at).abs() <= CONTACT_FRESH_S)
    }

    /// The object sample of `m` (its time in simulated seconds since the plant started), or
    /// `None` (counted) when it is not a pose in the palm frame.
    pub fn object(&mut self, m: &pb::ObjectState) -> Option<PoseSample> {
        let sample = (|| {
            if !(m.frame.is_empty() || m.frame == "palm") {
                return None;
            }
            let t = sim_seconds(&m.header)?;
            let p = m.position.as_ref()?;
            let q = m.orientation.as_ref()?;
            let n = (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
            if !(n.is_finite() && n > 0.5) {
                return None;
            }
            Some(PoseSample {
                t,
                position: [p.x, p.y, p.z],
                orientation: [q.w / n, q.x / n, q.y / n, q.z / n],
                contacts: self.touching(t),
                thumb: self.finger_touching(THUMB, t),
            })
        })();
        if sample.is_none() {
            self.refused += 1;
        }
        sample
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(t: f64) -> Option<pb::Header> {
        Some(pb::Header {
            stamp_ns: (t * 1e9) as u64,
            sequence: 1,
            source: "sim/left".into(),
            clock: pb::Clock::Sim as i32,
        })
    }

    #[test]
    fn counts_fresh_contacts_and_refuses_nonsense() {
        let mut o = Observer::default();
        for (f, on) in [
            (pb::Finger::Index, true),
            (pb::Finger::Thumb, true),
            (pb::Finger::Ring, false),
        ] {
            o.contact(&pb::ContactFrame {
                header: header(1.0),
                finger: f as i32,
                status: (if on {
                    pb::ContactStatus::InContact
                } else {
                    pb::ContactStatus::NoContact
                }) as i32,
                ..Default::default()
            });
        }
        o.contact(&pb::ContactFrame::default());
        assert_eq!(o.refused, 1);
        assert_eq!(o.touching(1.05), 2);
        assert_eq!(o.touching(2.0), 0, "stale contacts do not count");
        let good = pb::ObjectState {
            header: header(1.0),
            position: Some(pb::Vec3 {
                x: 0.05,
                y: 0.0,
                z: 0.03,
            }),
            orientation: Some(pb::Quat {
                w: 2.0,
                x: 0.0,
                y: 0.0,
                z: 0.0,
            }),
            frame: "palm".into(),
            ..Default::default()
        };
        let s = o.object(&good).expect("a palm-frame pose");
        assert_eq!(s.orientation, [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(s.contacts, 2);
        assert!(s.thumb, "the thumb is one of them");
        let world = pb::ObjectState {
            frame: "world".into(),
            ..good.clone()
        };
        assert!(o.object(&world).is_none());
        let no_pose = pb::ObjectState {
            position: None,
            ..good
        };
        assert!(o.object(&no_pose).is_none());
        assert_eq!(o.refused, 3);
    }
}
