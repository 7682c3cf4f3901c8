//! The sampler on data sampled from known Gaussian HMMs (synthetic): it recovers the number of
//! states and the segmentation, reproducibly for a seed; the protocol reports progress and
//! honours cancellation.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

use handsync_segmenter::{
    GaussianHmm, Observations, Progress, ProtocolSettings, SamplerSettings, SegmenterError,
    hamming_error, merge_minor_states, run_protocol, run_trial, select_best,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn data(dim: usize, seed: u64) -> (Observations, Vec<Vec<usize>>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let hmm = GaussianHmm::random(3, dim, 3.0, 0.97, &mut rng);
    let mut seqs = Vec::new();
    let mut labels = Vec::new();
    for _ in 0..3 {
        let (y, z) = hmm.sample(200, &mut rng);
        seqs.push(y);
        labels.push(z);
    }
    (Observations::new(dim, seqs).unwrap(), labels)
}

fn settings(iterations: usize) -> SamplerSettings {
    SamplerSettings {
        truncation: 8,
        iterations,
        burn_in: iterations / 2,
        ..SamplerSettings::default()
    }
}

#[test]
fn recovers_the_number_of_states_and_the_segmentation() {
    for (dim, seed) in [(2, 1), (3, 2), (4, 3)] {
        let (obs, truth) = data(dim, seed);
        let protocol = ProtocolSettings {
            trials: 2,
            seed: 10 + seed,
            threads: 2,
            progress_every: 1000,
        };
        let out = run_protocol(
            &obs,
            &settings(150),
            &protocol,
            &|_| {},
            &AtomicBool::new(false),
        )
        .unwrap();
        let (_, kept) = merge_minor_states(&out.best.state_sequences, 0.02);
        assert_eq!(kept.len(), 3, "d = {dim}: states {:?}", out.trials);
        let h = hamming_error(&out.best.state_sequences, &truth).unwrap();
        assert!(h < 0.02, "d = {dim}: Hamming error {h}");
    }
}

#[test]
fn a_trial_is_reproducible_from_seed_and_index() {
    let (obs, _) = data(3, 4);
    let s = settings(30);
    let no = AtomicBool::new(false);
    let a = run_trial(&obs, &s, 77, 3, &mut |_| {}, &no).unwrap();
    let b = run_trial(&obs, &s, 77, 3, &mut |_| {}, &no).unwrap();
    assert_eq!(a, b);
    assert_eq!(
        a.joint_log_likelihood.to_bits(),
        b.joint_log_likelihood.to_bits()
    );
    let c = run_trial(&obs, &s, 77, 4, &mut |_| {}, &no).unwrap();
    assert_ne!(a.joint_log_likelihood, c.joint_log_likelihood);
    let d = run_trial(&obs, &s, 78, 3, &mut |_| {}, &no).unwrap();
    assert_ne!(a.joint_log_likelihood, d.joint_log_likelihood);
}

#[test]
fn the_protocol_result_does_not_depend_on_threads() {
    let (obs, _) = data(2, 5);
    let s = settings(25);
    let run = |threads| {
        let p = ProtocolSettings {
            trials: 4,
            seed: 9,
            threads,
            progress_every: 5,
        };
        run_protocol(&obs, &s, &p, &|_| {}, &AtomicBool::new(false)).unwrap()
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one, two);
    // Trials re-run one by one (as a distributed service would) give the same best.
    let singles: Vec<_> = (0..4)
        .map(|t| run_trial(&obs, &s, 9, t, &mut |_| {}, &AtomicBool::new(false)).unwrap())
        .collect();
    assert_eq!(select_best(singles.into_iter().rev()).unwrap(), one.best);
}

#[test]
fn progress_is_reported_and_cancellation_stops_the_job() {
    let (obs, _) = data(2, 6);
    let s = settings(20);
    let p = ProtocolSettings {
        trials: 3,
        seed: 1,
        threads: 2,
        progress_every: 10,
    };
    let events = Mutex::new(Vec::new());
    run_protocol(
        &obs,
        &s,
        &p,
        &|e| events.lock().unwrap().push(e),
        &AtomicBool::new(false),
    )
    .unwrap();
    let events = events.into_inner().unwrap();
    let done = events
        .iter()
        .filter(|e| matches!(e, Progress::TrialDone { .. }))
        .count();
    let iters = events
        .iter()
        .filter(|e| matches!(e, Progress::Iterations { .. }))
        .count();
    assert_eq!(done, 3);
    assert_eq!(iters, 3 * 2);
    assert!(events.iter().any(|e| matches!(
        e,
        Progress::TrialDone {
            finished: 3,
            of: 3,
            ..
        }
    )));

    let cancel = AtomicBool::new(false);
    let r = run_protocol(
        &obs,
        &s,
        &p,
        &|_| cancel.store(true, Ordering::Relaxed),
        &cancel,
    );
    assert!(matches!(r, Err(SegmenterError::Cancelled)), "{r:?}");
}

#[test]
fn invalid_settings_are_rejected() {
    let (obs, _) = data(2, 7);
    let no = AtomicBool::new(false);
    let mut s = settings(10);
    s.truncation = 0;
    assert!(run_trial(&obs, &s, 0, 0, &mut |_| {}, &no).is_err());
    let mut s = settings(10);
    s.burn_in = 10;
    assert!(run_trial(&obs, &s, 0, 0, &mut |_| {}, &no).is_err());
    let mut s = settings(10);
    s.concentrations.alpha = f64::NAN;
    assert!(run_trial(&obs, &s, 0, 0, &mut |_| {}, &no).is_err());
}
