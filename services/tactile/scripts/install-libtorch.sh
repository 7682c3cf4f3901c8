#!/usr/bin/env bash
# Install libtorch 2.13.0 (CPU use) from PyPI's `torch==2.13.0` wheel into
# <repo>/.deps/torch (gitignored) so that tch 0.26 can link it.
# Idempotent: does nothing when the library is already in place.
# `--no-deps` keeps it to ≈540 MB (no cuDNN/cuBLAS wheels); tch only needs libtorch itself plus
# the CUDA runtime/CUPTI stubs libtorch_cuda links against. Python's `import torch` does NOT work
# from this install (it wants cuDNN) — see export-fixture.py for when you need real PyTorch.
# Afterwards build with:
#   export LIBTORCH="<repo>/.deps/torch/torch"
# (services/tactile/build.rs reads the same variable and writes an rpath, so no LD_LIBRARY_PATH).
set -euo pipefail
repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
target="${repo_root}/.deps/torch"
libtorch="${target}/torch"
version="2.13.0"
python="${PYTHON:-python3}"

if [[ ! -f "${libtorch}/lib/libtorch_cpu.so" ]]; then
  "${python}" -m pip install --quiet --disable-pip-version-check --no-deps \
    --target "${target}" "torch==${version}" \
    "nvidia-cuda-runtime==13.0.96" "nvidia-cuda-cupti==13.0.85"
fi
if [[ ! -f "${libtorch}/lib/libtorch_cpu.so" ]]; then
  echo "install-libtorch: ${libtorch}/lib/libtorch_cpu.so missing after pip install" >&2
  exit 1
fi
echo "LIBTORCH=${libtorch}"
