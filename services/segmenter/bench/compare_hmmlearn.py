#!/usr/bin/env python3
"""Baseline for the segmenter benchmark: hmmlearn's EM (GaussianHMM, full covariance) given the
true number of states, on the same synthetic reference data the Rust benchmark samples.

    HANDSYNC_BENCH_DATA=/tmp/segbench cargo bench -p handsync-segmenter   # writes data.csv
    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install hmmlearn
    /tmp/venv/bin/python services/segmenter/bench/compare_hmmlearn.py /tmp/segbench/data.csv

Prints, per random restart, the fit time, EM iterations, log-likelihood and the Hamming error of
the Viterbi path after optimal label matching (Hungarian algorithm, scipy).
"""
import sys
import time

import numpy as np
from hmmlearn import hmm
from scipy.optimize import linear_sum_assignment


def load(path):
    raw = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    seq = raw[:, 0].astype(int)
    labels = raw[:, 2].astype(int)
    x = raw[:, 3:]
    lengths = [int((seq == s).sum()) for s in np.unique(seq)]
    return x, labels, lengths


def hamming(inferred, truth):
    k = max(inferred.max(), truth.max()) + 1
    confusion = np.zeros((k, k))
    np.add.at(confusion, (inferred, truth), 1)
    rows, cols = linear_sum_assignment(-confusion)
    return 1.0 - confusion[rows, cols].sum() / len(truth)


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "data.csv"
    restarts = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    x, labels, lengths = load(path)
    print(f"data: {len(lengths)} sequences, {x.shape[0]} steps, {x.shape[1]} dims")
    best = None
    total = 0.0
    for seed in range(restarts):
        model = hmm.GaussianHMM(n_components=3, covariance_type="full", n_iter=200,
                                tol=1e-4, random_state=seed)
        t0 = time.perf_counter()
        model.fit(x, lengths)
        fit = time.perf_counter() - t0
        t1 = time.perf_counter()
        ll, path_ = model.decode(x, lengths)
        dec = time.perf_counter() - t1
        total += fit + dec
        h = hamming(path_, labels)
        iters = len(model.monitor_.history)
        print(f"restart {seed}: fit {fit * 1e3:.1f} ms ({iters} EM iterations, "
              f"{fit / max(iters, 1) * 1e3:.2f} ms/iteration), Viterbi {dec * 1e3:.1f} ms, "
              f"log-lik {ll:.1f}, Hamming error {100 * h:.3f} %")
        if best is None or ll > best[0]:
            best = (ll, h, seed)
    print(f"best of {restarts} restarts by log-likelihood: restart {best[2]}, "
          f"Hamming error {100 * best[1]:.3f} %; total time {total:.2f} s")


if __name__ == "__main__":
    main()
