//! Segmentation accuracy: Hamming error after the optimal one-to-one matching of inferred
//! state labels to true labels (Hungarian algorithm on the confusion matrix).

/// Optimal assignment maximising `weight[i][j]` (square n × n) by the Hungarian algorithm
/// (Kuhn–Munkres, O(n³), shortest-augmenting-path form). Returns `assign[i] = j`.
pub fn max_weight_assignment(weight: &[Vec<f64>]) -> Vec<usize> {
    let n = weight.len();
    if n == 0 {
        return Vec::new();
    }
    // Minimise cost = −weight. 1-based potentials as in the classic formulation.
    let cost = |i: usize, j: usize| -weight[i - 1][j - 1];
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; n + 1];
    let mut p = vec![0usize; n + 1];
    let mut way = vec![0usize; n + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![f64::INFINITY; n + 1];
        let mut used = vec![false; n + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0;
            for j in 1..=n {
                if !used[j] {
                    let cur = cost(i0, j) - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=n {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut assign = vec![0; n];
    for j in 1..=n {
        if p[j] > 0 {
            assign[p[j] - 1] = j - 1;
        }
    }
    assign
}

/// Fraction of steps whose inferred label, mapped to a true label by the best one-to-one
/// matching, differs from the true label (inferred states left unmatched count as errors).
/// Sequences are paired in order; returns `None` when lengths differ or there are no steps.
pub fn hamming_error(inferred: &[Vec<usize>], truth: &[Vec<usize>]) -> Option<f64> {
    if inferred.len() != truth.len() || inferred.iter().zip(truth).any(|(a, b)| a.len() != b.len())
    {
        return None;
    }
    let total: usize = truth.iter().map(Vec::len).sum();
    if total == 0 {
        return None;
    }
    let a = best_assignment(inferred, truth);
    let matched: f64 = (0..a.confusion.len())
        .map(|i| a.confusion[i][a.assign[i]])
        .sum();
    Some(1.0 - matched / total as f64)
}

/// The confusion matrix of inferred × true labels and the assignment of inferred to true
/// labels that maximises the matched samples.
struct Assignment {
    /// Number of inferred labels.
    inferred_labels: usize,
    /// Number of true labels.
    true_labels: usize,
    /// Square, n × n with n the larger label count: samples per (inferred, true) pair.
    confusion: Vec<Vec<f64>>,
    /// `assign[inferred] = true` label.
    assign: Vec<usize>,
}

fn best_assignment(inferred: &[Vec<usize>], truth: &[Vec<usize>]) -> Assignment {
    let ki = inferred.iter().flatten().max().map_or(0, |m| m + 1);
    let kt = truth.iter().flatten().max().map_or(0, |m| m + 1);
    let n = ki.max(kt);
    let mut confusion = vec![vec![0.0; n]; n];
    for (a, b) in inferred.iter().zip(truth) {
        for (&i, &t) in a.iter().zip(b) {
            confusion[i][t] += 1.0;
        }
    }
    let assign = max_weight_assignment(&confusion);
    Assignment {
        inferred_labels: ki,
        true_labels: kt,
        confusion,
        assign,
    }
}

/// The best matching of inferred labels to true labels (`map[inferred] = true`), by the same
/// criterion as [`hamming_error`]; `None` where an inferred label matches no true label.
pub fn match_labels(inferred: &[Vec<usize>], truth: &[Vec<usize>]) -> Vec<Option<usize>> {
    let Assignment {
        inferred_labels: ki,
        true_labels: kt,
        confusion,
        assign,
    } = best_assignment(inferred, truth);
    (0..ki)
        .map(|i| {
            let j = assign[i];
            (j < kt && confusion[i][j] > 0.0).then_some(j)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute_force(w: &[Vec<f64>]) -> f64 {
        fn rec(w: &[Vec<f64>], i: usize, used: &mut Vec<bool>) -> f64 {
            if i == w.len() {
                return 0.0;
            }
            let mut best = f64::NEG_INFINITY;
            for j in 0..w.len() {
                if !used[j] {
                    used[j] = true;
                    best = best.max(w[i][j] + rec(w, i + 1, used));
                    used[j] = false;
                }
            }
            best
        }
        rec(w, 0, &mut vec![false; w.len()])
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn hungarian_matches_brute_force(n in 1usize..6, seed in proptest::collection::vec(0u32..50, 36)) {
            let w: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| seed[i * 6 + j] as f64).collect()).collect();
            let a = max_weight_assignment(&w);
            let mut seen = vec![false; n];
            for &j in &a { prop_assert!(!seen[j]); seen[j] = true; }
            let total: f64 = (0..n).map(|i| w[i][a[i]]).sum();
            prop_assert_eq!(total, brute_force(&w));
        }

        #[test]
        fn relabelling_does_not_change_the_error(labels in proptest::collection::vec(0usize..3, 1..60)) {
            let perm = [2usize, 0, 1];
            let relabelled: Vec<usize> = labels.iter().map(|&l| perm[l]).collect();
            prop_assert_eq!(hamming_error(&[relabelled], std::slice::from_ref(&labels)), Some(0.0));
        }
    }

    #[test]
    fn counts_errors_and_unmatched_states() {
        let truth = vec![vec![0, 0, 0, 1, 1, 1]];
        let inferred = vec![vec![5, 5, 5, 2, 2, 7]];
        let e = hamming_error(&inferred, &truth).unwrap();
        assert!((e - 1.0 / 6.0).abs() < 1e-12);
        assert_eq!(hamming_error(&[vec![0]], &[vec![0, 1]]), None);
        let m = match_labels(&inferred, &truth);
        assert_eq!(m[5], Some(0));
        assert_eq!(m[2], Some(1));
        assert_eq!(m[7], None);
    }
}
