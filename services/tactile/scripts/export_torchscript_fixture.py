#!/usr/bin/env python3
"""Exports the TorchScript fixture of handsync-tactile's interop test and its known outputs.

Needs real PyTorch (`pip install torch==2.13.0` in a separate venv, e.g. /tmp/venv-torch; the
--no-deps libtorch of install-libtorch.sh cannot `import torch`). Run from anywhere:

    /tmp/venv-torch/bin/python services/tactile/scripts/export_torchscript_fixture.py

Writes services/tactile/tests/fixtures/contact_normal_2x200.pt (torch.jit.script of
ContactNormalNet with seeded random weights and a non-trivial input normalisation) and
contact_normal_2x200.json (inputs, the module's outputs, versions). The weights are random,
not trained: the fixture checks that tch runs the PyTorch module exactly, nothing more."""

import json
import pathlib
import sys

import torch

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from contact_normal_net import ELECTRODES, ContactNormalNet  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
OUT = HERE.parent / "tests" / "fixtures"


def main() -> None:
    torch.manual_seed(0)
    net = ContactNormalNet(hidden_layers=2, width=200)
    with torch.no_grad():
        net.mean.copy_(torch.randn(ELECTRODES) * 5.0)
        net.std.copy_(torch.rand(ELECTRODES) * 9.0 + 1.0)
    net.eval()
    inputs = torch.randn(8, ELECTRODES) * 20.0
    scripted = torch.jit.script(net)
    with torch.no_grad():
        outputs = scripted(inputs)
        eager = net(inputs)
    assert torch.allclose(outputs, eager, atol=1e-6)
    OUT.mkdir(parents=True, exist_ok=True)
    pt = OUT / "contact_normal_2x200.pt"
    scripted.save(str(pt))
    meta = {
        "module": pt.name,
        "architecture": {"hidden_layers": 2, "width": 200},
        "torch_version": torch.__version__,
        "seed": 0,
        "inputs": inputs.tolist(),
        "outputs": outputs.tolist(),
    }
    (OUT / "contact_normal_2x200.json").write_text(json.dumps(meta, indent=1) + "\n")
    print(f"wrote {pt} ({pt.stat().st_size} bytes) and its outputs")


if __name__ == "__main__":
    main()
