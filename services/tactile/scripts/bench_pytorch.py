#!/usr/bin/env python3
"""PyTorch-side latency of the contact-normal network, for `cargo bench -p handsync-tactile`
(which runs this when a full-PyTorch Python is available: $HANDSYNC_TORCH_PYTHON or
/tmp/venv-torch/bin/python). Loads the TorchScript module given, rebuilds the same weights as an
eager nn.Module, and times forward passes (no_grad) at batch 1 and 4.

Prints one JSON object per line: {"name", "batch", "p50_us", "p99_us", "iters"}."""

import json
import pathlib
import sys
import time

import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from contact_normal_net import ELECTRODES, ContactNormalNet  # noqa: E402


def timed(fn, x, iters):
    for _ in range(200):
        fn(x)
    samples = []
    for _ in range(iters):
        t0 = time.perf_counter_ns()
        fn(x)
        samples.append(time.perf_counter_ns() - t0)
    samples.sort()
    return samples[len(samples) // 2] / 1e3, samples[min(len(samples) - 1, int(len(samples) * 0.99))] / 1e3


def main() -> None:
    path = sys.argv[1]
    iters = int(sys.argv[2]) if len(sys.argv) > 2 else 5000
    threads = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    torch.set_num_threads(threads)
    scripted = torch.jit.load(path)
    scripted.eval()
    named = dict(scripted.named_parameters())
    width = named["net.0.weight"].shape[0]
    layers = sum(1 for k in named if k.endswith(".weight")) - 1
    eager = ContactNormalNet(layers, width)
    eager.load_state_dict({k: v.detach().clone() for k, v in named.items()})
    eager.eval()
    traced = torch.jit.trace(eager, torch.zeros(1, ELECTRODES))
    with torch.no_grad():
        for batch in (1, 4):
            x = torch.randn(batch, ELECTRODES) * 20.0
            assert torch.allclose(eager(x), scripted(x), atol=1e-6)
            for name, fn in (("pytorch eager", eager), ("pytorch torchscript (loaded)", scripted),
                             ("pytorch traced", traced)):
                p50, p99 = timed(fn, x, iters)
                print(json.dumps({"name": name, "batch": batch, "p50_us": p50, "p99_us": p99,
                                  "iters": iters, "threads": threads}))


if __name__ == "__main__":
    main()
