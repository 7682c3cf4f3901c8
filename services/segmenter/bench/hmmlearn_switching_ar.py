#!/usr/bin/env python3
"""Baseline for the switching-AR comparison: hmmlearn's GaussianHMM (EM, full covariance) given
the true number of states K, on the sequences `examples/switching_ar.rs` writes.

    python3 -m venv /tmp/hmml && /tmp/hmml/bin/pip install hmmlearn numpy scipy
    /tmp/hmml/bin/python services/segmenter/bench/hmmlearn_switching_ar.py DATA.csv [K] [RESTARTS]

DATA.csv: header `sequence,t,label,y0,y1,...`, one row per step. Fits RESTARTS (default 5) random
restarts, keeps the one of highest log-likelihood, decodes it (Viterbi) and prints one JSON line:
{"hamming": error after optimal label matching (Hungarian), "states": distinct states in the
Viterbi path, "k": K, "restarts": RESTARTS, "fit_s": total fit + decode wall time in seconds, "cpu_s": the same
in process CPU time,
"em_iterations": EM iterations of the kept restart, "hmmlearn": version}.
"""
import json
import os
import sys
import time

import hmmlearn
import numpy as np
from hmmlearn import hmm

# The CSV loader and the Hamming error are the benchmark baseline's (same folder).
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_hmmlearn import hamming, load  # noqa: E402


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "data.csv"
    k = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    restarts = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    x, labels, lengths = load(path)
    best = None
    t0 = time.perf_counter()
    c0 = time.process_time()
    for seed in range(restarts):
        model = hmm.GaussianHMM(n_components=k, covariance_type="full", n_iter=200,
                                tol=1e-4, random_state=seed)
        model.fit(x, lengths)
        ll, path_ = model.decode(x, lengths)
        if best is None or ll > best[0]:
            best = (ll, path_, len(model.monitor_.history))
    elapsed = time.perf_counter() - t0
    cpu = time.process_time() - c0
    ll, path_, iters = best
    print(json.dumps({
        "hamming": hamming(path_, labels),
        "states": int(len(np.unique(path_))),
        "k": k,
        "restarts": restarts,
        "fit_s": elapsed,
        "cpu_s": cpu,
        "em_iterations": iters,
        "log_likelihood": float(ll),
        "hmmlearn": hmmlearn.__version__,
    }))


if __name__ == "__main__":
    main()
