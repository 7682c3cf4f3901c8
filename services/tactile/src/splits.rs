//! Train/test splits of Table IV: 75/25, repeated over folds.
//!
//! * random: a fresh seeded shuffle per fold (the paper's protocol);
//! * blocked: fold k holds out ONE contiguous window of 25 % of the rows starting at row
//!   ⌊k·N/folds⌋ (wrapping around the end), so consecutive, correlated rows do not leak from
//!   the training set into the test set (except at the window's two edges).

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// Row indices of one fold.
#[derive(Debug, Clone, PartialEq)]
pub struct Split {
    /// Training rows.
    pub train: Vec<usize>,
    /// Test rows.
    pub test: Vec<usize>,
}

fn test_len(n: usize, test_fraction: f64) -> usize {
    ((n as f64 * test_fraction).round() as usize).clamp(1, n.saturating_sub(1))
}

/// `folds` random splits of `n` rows, `test_fraction` of them held out, seeded.
pub fn random_splits(n: usize, folds: usize, test_fraction: f64, seed: u64) -> Vec<Split> {
    let n_test = test_len(n, test_fraction);
    (0..folds)
        .map(|k| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(k as u64));
            let mut idx: Vec<usize> = (0..n).collect();
            idx.shuffle(&mut rng);
            let train = idx.split_off(n_test);
            Split { train, test: idx }
        })
        .collect()
}

/// `folds` blocked splits of `n` time-ordered rows (see the module docs).
pub fn blocked_splits(n: usize, folds: usize, test_fraction: f64) -> Vec<Split> {
    let n_test = test_len(n, test_fraction);
    (0..folds)
        .map(|k| {
            let start = k * n / folds.max(1);
            let mut held = vec![false; n];
            let test: Vec<usize> = (0..n_test).map(|j| (start + j) % n).collect();
            for &t in &test {
                held[t] = true;
            }
            let train = (0..n).filter(|&i| !held[i]).collect();
            Split { train, test }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn check_partition(s: &Split, n: usize, n_test: usize) {
        assert_eq!(s.test.len(), n_test);
        assert_eq!(s.train.len() + s.test.len(), n);
        let mut all: Vec<usize> = s.train.iter().chain(&s.test).copied().collect();
        all.sort_unstable();
        assert_eq!(all, (0..n).collect::<Vec<_>>());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        #[test]
        fn splits_partition_the_rows(n in 4usize..400, folds in 1usize..25, seed in 0u64..100) {
            let n_test = test_len(n, 0.25);
            for s in random_splits(n, folds, 0.25, seed) { check_partition(&s, n, n_test); }
            for s in blocked_splits(n, folds, 0.25) {
                check_partition(&s, n, n_test);
                // contiguous modulo n
                for w in s.test.windows(2) { prop_assert_eq!(w[1], (w[0] + 1) % n); }
            }
        }
    }

    #[test]
    fn random_folds_differ_and_are_reproducible() {
        let a = random_splits(100, 3, 0.25, 7);
        assert_ne!(a[0].test, a[1].test);
        assert_eq!(a, random_splits(100, 3, 0.25, 7));
    }
}
