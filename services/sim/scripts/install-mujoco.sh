#!/usr/bin/env bash
# Install the MuJoCo 3.17.0 shared library from PyPI's `mujoco==3.17.0` wheel into
# <repo>/.deps/mujoco (gitignored) and make it linkable by mujoco-rs 7.0.0+mj-3.17.0.
# Idempotent: does nothing when the library is already in place.
# Afterwards build with:
#   export MUJOCO_DYNAMIC_LINK_DIR="<repo>/.deps/mujoco/mujoco"
# (services/sim/build.rs reads the same variable and writes an rpath, so no LD_LIBRARY_PATH).
set -euo pipefail
repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
target="${repo_root}/.deps/mujoco"
libdir="${target}/mujoco"
version="3.17.0"
python="${PYTHON:-python3}"

if [[ ! -f "${libdir}/libmujoco.so.${version}" ]]; then
  "${python}" -m pip install --quiet --disable-pip-version-check --no-deps \
    --target "${target}" "mujoco==${version}"
fi
if [[ ! -f "${libdir}/libmujoco.so.${version}" ]]; then
  echo "install-mujoco: ${libdir}/libmujoco.so.${version} missing after pip install" >&2
  exit 1
fi
ln -sfn "libmujoco.so.${version}" "${libdir}/libmujoco.so"
echo "MUJOCO_DYNAMIC_LINK_DIR=${libdir}"
