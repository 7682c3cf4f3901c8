//! A demonstration as the bus carried it → the segmenter's demonstration format (Appendix D:
//! object pose and fingertips by "motion capture", fingertip pressures).
//!
//! The sim in demonstration mode (`handsync-sim --teacher rolling`) publishes the object pose
//! in the palm frame (250 Hz), the joint state (1 kHz), the ground-truth contacts per finger
//! (with their normal force) and the teacher's phase. The motion-capture stream is one sample
//! per object pose: the object, the fingertip sites by forward kinematics of the latest joint
//! state at or before it (`handsync-hand`), and the teacher's phase at that time as the
//! ground-truth label. The pressure stream is one sample per contact tick: each finger's
//! contact normal force (N; 0 without contact). The capture frame is the palm.

use std::collections::BTreeMap;

use handsync_hand::{Finger, HandModel};
use handsync_segmenter::{Demonstration, MocapSample, PressureSample};
use nalgebra::SVector;

use crate::error::LabError;

/// The segmenter's finger order (thumb, index, middle, ring) as the hand model's fingers.
pub const SEGMENTER_FINGERS: [Finger; 4] =
    [Finger::Thumb, Finger::Index, Finger::Middle, Finger::Ring];

/// What a demonstration run received, each stream in arrival order (times in s, SIM clock).
#[derive(Debug, Default, Clone)]
pub struct DemoRecording {
    /// (t, position, orientation w x y z), palm frame.
    pub object: Vec<(f64, [f64; 3], [f64; 4])>,
    /// (t, q) of the 16 joints, model order.
    pub joints: Vec<(f64, [f64; 16])>,
    /// (t, finger, normal force N).
    pub contacts: Vec<(f64, Finger, f64)>,
    /// (t, label).
    pub phases: Vec<(f64, u32)>,
}

/// Samples lost on the way or left out of the demonstration.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct AssemblyStats {
    /// Object poses kept (each with fingertips and a label).
    pub mocap: usize,
    /// Pressure ticks kept (all four fingers present).
    pub pressure: usize,
    /// Object poses before the first joint state or teacher phase (no fingertips or label).
    pub mocap_dropped: usize,
    /// Pressure ticks with a finger missing.
    pub pressure_incomplete: usize,
}

fn sorted<T: Clone>(v: &[(f64, T)]) -> Vec<(f64, T)> {
    let mut v = v.to_vec();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v.dedup_by(|a, b| a.0 == b.0);
    v
}

/// The latest entry at or before `t` (entries sorted by time).
fn at_or_before<T>(v: &[(f64, T)], t: f64) -> Option<&T> {
    let i = v.partition_point(|(s, _)| *s <= t + 1e-12);
    i.checked_sub(1).map(|i| &v[i].1)
}

impl DemoRecording {
    /// The demonstration `name`; an error when a stream is empty.
    pub fn assemble(
        &self,
        name: &str,
        hand: &HandModel,
    ) -> Result<(Demonstration, AssemblyStats), LabError> {
        for (what, n) in [
            ("object states", self.object.len()),
            ("joint states", self.joints.len()),
            ("contacts", self.contacts.len()),
            ("teacher phases", self.phases.len()),
        ] {
            if n == 0 {
                return Err(LabError::Invalid(format!(
                    "demonstration {name}: no {what} received"
                )));
            }
        }
        let joints = sorted(&self.joints);
        let phases = sorted(&self.phases);
        let object: Vec<_> = sorted(
            &self
                .object
                .iter()
                .map(|(t, p, q)| (*t, (*p, *q)))
                .collect::<Vec<_>>(),
        );
        let mut stats = AssemblyStats::default();
        let mut mocap = Vec::with_capacity(object.len());
        for (t, (p, q)) in &object {
            let (Some(joint_q), Some(label)) =
                (at_or_before(&joints, *t), at_or_before(&phases, *t))
            else {
                stats.mocap_dropped += 1;
                continue;
            };
            let fingertips = SEGMENTER_FINGERS.map(|f| {
                let i = f.index();
                let q4 = SVector::<f64, 4>::from_fn(|k, _| joint_q[4 * i + k]);
                let tip = hand.fingertip_position(f, &q4);
                [tip.x, tip.y, tip.z]
            });
            mocap.push(MocapSample {
                t: *t,
                object_position: *p,
                object_orientation: *q,
                fingertips,
                label: Some(*label as usize),
            });
        }
        let mut ticks: BTreeMap<u64, [Option<f64>; 4]> = BTreeMap::new();
        let mut tick_time = BTreeMap::new();
        for (t, finger, force) in &self.contacts {
            let key = (t * 1e6).round() as u64;
            tick_time.insert(key, *t);
            let slot = SEGMENTER_FINGERS
                .iter()
                .position(|f| f == finger)
                .unwrap_or(0);
            ticks.entry(key).or_insert([None; 4])[slot] = Some(force.max(0.0));
        }
        let mut pressure = Vec::with_capacity(ticks.len());
        for (key, forces) in ticks {
            if forces.iter().any(Option::is_none) {
                stats.pressure_incomplete += 1;
                continue;
            }
            pressure.push(PressureSample {
                t: tick_time[&key],
                pressure: forces.map(|f| f.unwrap_or(0.0)),
            });
        }
        stats.mocap = mocap.len();
        stats.pressure = pressure.len();
        if mocap.len() < 2 || pressure.len() < 2 {
            return Err(LabError::Invalid(format!(
                "demonstration {name}: {} motion-capture and {} pressure samples (need 2 each)",
                mocap.len(),
                pressure.len()
            )));
        }
        Ok((
            Demonstration {
                name: name.to_string(),
                mocap,
                pressure,
            },
            stats,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_become_the_segmenter_format() {
        let hand = HandModel::allegro_left();
        let mut r = DemoRecording::default();
        let q = [0.1; 16];
        for k in 0..10 {
            let t = k as f64 * 0.004;
            r.object
                .push((t, [0.055, 0.0, 0.035], [1.0, 0.0, 0.0, 0.0]));
            r.joints.push((t - 0.001, q));
            r.phases.push((t, (k / 5) as u32));
        }
        for k in 0..3 {
            let t = k as f64 * 0.02;
            for (i, f) in Finger::ALL.iter().enumerate() {
                r.contacts.push((t, *f, i as f64 + 0.5));
            }
        }
        // A tick missing the ring finger is left out.
        r.contacts.push((0.07, Finger::Thumb, 1.0));
        let (d, stats) = r.assemble("demo-0", &hand).expect("assembled");
        assert_eq!(stats.mocap, 10);
        assert_eq!((stats.pressure, stats.pressure_incomplete), (3, 1));
        assert_eq!(d.mocap[7].label, Some(1));
        // thumb first: the model's thumb (index 3) had force 3.5.
        assert_eq!(d.pressure[0].pressure, [3.5, 0.5, 1.5, 2.5]);
        let q4 = SVector::<f64, 4>::repeat(0.1);
        let thumb = hand.fingertip_position(Finger::Thumb, &q4);
        assert!((d.mocap[0].fingertips[0][0] - thumb.x).abs() < 1e-12);
        let dir = std::env::temp_dir().join(format!("lab-demo-{}", std::process::id()));
        d.write(&dir).expect("written");
        let back = Demonstration::load(&dir, "demo-0").expect("loads");
        assert_eq!(back.mocap.len(), 10);
        assert!(back.has_labels());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_empty_stream_is_a_clear_error() {
        let e = DemoRecording::default()
            .assemble("x", &HandModel::allegro_left())
            .unwrap_err();
        assert!(e.to_string().contains("no object states"), "{e}");
    }
}
