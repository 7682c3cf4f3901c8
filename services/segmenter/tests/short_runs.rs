//! Segment cleaning: runs shorter than `min_run_s` join the run before them.

use handsync_segmenter::{PlanSettings, merge_short_runs, segment_sequences};

#[test]
fn a_short_run_between_two_actions_joins_the_one_before() {
    let seq = vec![vec![0, 0, 0, 0, 5, 1, 1, 1, 1, 7, 7, 0, 0, 0, 0]];
    let out = merge_short_runs(&seq, &[3]);
    assert_eq!(out[0], vec![0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0]);
}

#[test]
fn short_runs_at_the_start_take_the_first_long_run() {
    let seq = vec![vec![4, 2, 2, 2, 2, 9], vec![3, 3]];
    let out = merge_short_runs(&seq, &[2, 5]);
    assert_eq!(out[0], vec![2, 2, 2, 2, 2, 2]);
    assert_eq!(out[1], vec![3, 3], "no run long enough: left as it is");
}

#[test]
fn the_minimum_duration_is_applied_at_each_demonstrations_rate() {
    let settings = PlanSettings {
        min_state_fraction: 0.0,
        min_run_s: 0.1,
        ..PlanSettings::default()
    };
    // A 3-step run of state 2: 0.06 s at 50 Hz (merged), 0.3 s at 10 Hz (kept).
    let seq = vec![0, 0, 0, 0, 0, 0, 2, 2, 2, 1, 1, 1, 1, 1, 1];
    let (fast, kept_fast) = segment_sequences(std::slice::from_ref(&seq), Some(&[50.0]), &settings);
    assert!(!fast[0].contains(&2));
    assert_eq!(kept_fast, vec![0, 1]);
    let (slow, kept_slow) = segment_sequences(std::slice::from_ref(&seq), Some(&[10.0]), &settings);
    assert_eq!(slow[0], seq);
    assert_eq!(kept_slow, vec![0, 1, 2]);
    let (none, _) = segment_sequences(std::slice::from_ref(&seq), None, &settings);
    assert_eq!(none[0], seq, "without rates no run is merged");
}
