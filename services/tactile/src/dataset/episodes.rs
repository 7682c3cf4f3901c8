//! Contact episodes of a recording and per-episode re-taring (issue 19).
//!
//! The tactile service feeds f_NN the electrodes relative to their resting values, the rest
//! followed while the finger is out of contact ([`crate::ContactEstimator`]): every contact is
//! seen relative to the rest just before it. A recording of in-contact rows only (the shared
//! BioTac trial: its no-contact rows were cut) has no resting rows; what comes closest is each
//! contact's first rows, where the pressure has only just crossed the contact threshold. So a
//! recording is cut into contact episodes where the electrodes jump back to near rest, and each
//! episode is tared by the mean of its first rows, the way the service would see it.

use std::ops::Range;

use super::Sample;
use crate::{ELECTRODE_COUNT, TactileError};

/// How episodes are found (raw electrode units, L1 over the 19 electrodes).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeOptions {
    /// A new episode starts at a row whose L1 change from the previous row exceeds this...
    pub jump: f64,
    /// ...and whose own L1 magnitude is below this (back near rest).
    pub near_rest: f64,
    /// Episodes shorter than this are merged into the one before.
    pub min_len: usize,
    /// Rows at an episode's start whose mean is its tare.
    pub onset_rows: usize,
}

impl Default for EpisodeOptions {
    fn default() -> Self {
        EpisodeOptions {
            jump: 60.0,
            near_rest: 250.0,
            min_len: 5,
            onset_rows: 3,
        }
    }
}

fn l1(a: &[f32; ELECTRODE_COUNT]) -> f64 {
    a.iter().map(|v| f64::from(v.abs())).sum()
}

/// The contact episodes of `samples` (time order), as consecutive row ranges covering them all.
pub fn contact_episodes(samples: &[Sample], options: &EpisodeOptions) -> Vec<Range<usize>> {
    let mut starts = vec![0usize];
    for i in 1..samples.len() {
        let mut step = [0f32; ELECTRODE_COUNT];
        for (d, (a, b)) in step
            .iter_mut()
            .zip(samples[i].electrodes.iter().zip(&samples[i - 1].electrodes))
        {
            *d = a - b;
        }
        let last = starts[starts.len() - 1];
        if l1(&step) > options.jump
            && l1(&samples[i].electrodes) < options.near_rest
            && i - last >= options.min_len.max(1)
        {
            starts.push(i);
        }
    }
    let mut out = Vec::with_capacity(starts.len());
    for (k, &s) in starts.iter().enumerate() {
        let e = starts.get(k + 1).copied().unwrap_or(samples.len());
        if s < e {
            out.push(s..e);
        }
    }
    out
}

/// `samples` with each contact episode's electrodes minus the mean of its first
/// [`EpisodeOptions::onset_rows`] rows; the normals are unchanged.
pub fn retare_per_episode(
    samples: &[Sample],
    options: &EpisodeOptions,
) -> Result<Vec<Sample>, TactileError> {
    if options.onset_rows == 0 {
        return Err(TactileError::Invalid(
            "re-taring needs at least one onset row".into(),
        ));
    }
    let mut out = samples.to_vec();
    for range in contact_episodes(samples, options) {
        let onset = &samples[range.start..(range.start + options.onset_rows).min(range.end)];
        let mut tare = [0f64; ELECTRODE_COUNT];
        for s in onset {
            for (t, v) in tare.iter_mut().zip(&s.electrodes) {
                *t += f64::from(*v) / onset.len() as f64;
            }
        }
        for s in &mut out[range] {
            for (v, t) in s.electrodes.iter_mut().zip(&tare) {
                *v = (f64::from(*v) - t) as f32;
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(level: f32) -> Sample {
        Sample {
            electrodes: [level; ELECTRODE_COUNT],
            normal: [0.0, 0.0, 1.0],
        }
    }

    /// Two presses: rest+5 rising to 50 per electrode, then a jump back to rest−3 and up again.
    fn two_presses() -> Vec<Sample> {
        let mut v: Vec<Sample> = (0..10).map(|k| s(5.0 + 5.0 * k as f32)).collect();
        v.extend((0..8).map(|k| s(-3.0 + 6.0 * k as f32)));
        v
    }

    #[test]
    fn episodes_split_where_the_electrodes_fall_back_to_rest() {
        let v = two_presses();
        assert_eq!(
            contact_episodes(&v, &EpisodeOptions::default()),
            vec![0..10, 10..18]
        );
        // too short an episode is merged into the previous one
        let short = EpisodeOptions {
            min_len: 20,
            ..Default::default()
        };
        assert_eq!(contact_episodes(&v, &short), vec![0..18]);
        assert!(contact_episodes(&[], &EpisodeOptions::default()).is_empty());
    }

    #[test]
    fn each_episode_is_tared_by_its_onset() {
        let v = two_presses();
        let o = EpisodeOptions {
            onset_rows: 1,
            ..Default::default()
        };
        let t = retare_per_episode(&v, &o).unwrap();
        assert_eq!(t[0].electrodes[0], 0.0);
        assert_eq!(t[9].electrodes[3], 45.0);
        assert_eq!(t[10].electrodes[0], 0.0);
        assert_eq!(t[17].electrodes[18], 42.0);
        assert_eq!(t[17].normal, v[17].normal);
        assert!(retare_per_episode(&v, &EpisodeOptions { onset_rows: 0, ..o }).is_err());
    }
}
