#!/usr/bin/env bash
# Builds zenoh's standalone ROS 2 bridge, `zenoh-bridge-ros2dds`, at the zenoh version handsync
# pins (1.10.2), into .deps/ros2-bridge/bin/. handsync-ros2 talks to ROS 2 through it (see
# services/ros2/README.md). `make ros2-bridge` (part of `make test`, hence CI) runs it: the
# end-to-end test services/ros2/tests/cyclonedds.rs runs the bridge. A cold build compiles
# zenoh and CycloneDDS (C, via the `cyclors` crate, which needs cmake and, for bindgen,
# libclang); it is cargo's dev profile without debug information, the versions pinned by
# deploy/ros2/bridge/Cargo.lock. Idempotent: it rebuilds only when deploy/ros2/bridge changed
# (a hash of its Cargo.toml, Cargo.lock and src/ kept beside the binary).
#
# Needs: cargo, a C/C++ compiler, python3 (for cmake and libclang from PyPI when the system has
# none). Usage: deploy/ros2/build-bridge.sh   (env JOBS=N caps parallel jobs; BRIDGE_DEST=DIR
# installs elsewhere; KEEP_BUILD=1 keeps the build folder DEST/build, ~1 GB, for quick rebuilds)
set -euo pipefail

VERSION=1.10.2
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
DEST="${BRIDGE_DEST:-$ROOT/.deps/ros2-bridge}"
TOOLS="$DEST/tools"      # a venv with cmake and libclang when the system lacks them
mkdir -p "$DEST"

SRC="$ROOT/deploy/ros2/bridge"
source_hash="$(cd "$SRC" && find Cargo.toml Cargo.lock src -type f | LC_ALL=C sort | xargs sha256sum | sha256sum | cut -d' ' -f1)"
if [[ -x "$DEST/bin/zenoh-bridge-ros2dds" ]] && "$DEST/bin/zenoh-bridge-ros2dds" --version 2>/dev/null | grep -q "$VERSION" \
    && [[ "$(cat "$DEST/source.sha256" 2>/dev/null)" == "$source_hash" ]]; then
    echo "zenoh-bridge-ros2dds $VERSION already in $DEST/bin (deploy/ros2/bridge unchanged)"
    exit 0
fi

need_venv=0
command -v cmake >/dev/null || need_venv=1
if [[ -z "${LIBCLANG_PATH:-}" ]] && ! ldconfig -p 2>/dev/null | grep -q 'libclang\.so'; then
    need_venv=1
fi
if [[ $need_venv == 1 ]]; then
    if [[ ! -x "$TOOLS/bin/python" ]]; then
        python3 -m venv "$TOOLS"
    fi
    "$TOOLS/bin/pip" install --quiet 'cmake>=3.20,<4' 'libclang==18.1.1'
    export PATH="$TOOLS/bin:$PATH"
    if [[ -z "${LIBCLANG_PATH:-}" ]] && ! ldconfig -p 2>/dev/null | grep -q 'libclang\.so'; then
        LIBCLANG_PATH="$("$TOOLS/bin/python" -c 'import clang, os; print(os.path.join(os.path.dirname(clang.__file__), "native"))')"
        export LIBCLANG_PATH
    fi
fi
# bindgen (in cyclors' build) parses libc headers; a libclang without its resource directory
# (PyPI's) finds no stddef.h: give it the C compiler's own.
if [[ -z "${BINDGEN_EXTRA_CLANG_ARGS:-}" ]]; then
    BINDGEN_EXTRA_CLANG_ARGS="-I$(cc -print-file-name=include)"
    export BINDGEN_EXTRA_CLANG_ARGS
fi
echo "cmake: $(command -v cmake) ($(cmake --version | head -1)); LIBCLANG_PATH=${LIBCLANG_PATH:-system}; BINDGEN_EXTRA_CLANG_ARGS=$BINDGEN_EXTRA_CLANG_ARGS"

start=$(date +%s)
# The upstream standalone bridge is not on crates.io; the plugin is. deploy/ros2/bridge is the
# smallest program that runs it (zenoh runtime + the plugin linked statically).
rm -f "$DEST/source.sha256"
CARGO_PROFILE_DEV_DEBUG=0 cargo install --path "$SRC" --locked --force --debug --root "$DEST" \
    --target-dir "$DEST/build" ${JOBS:+--jobs "$JOBS"}
echo "$source_hash" >"$DEST/source.sha256"
[[ "${KEEP_BUILD:-0}" == 1 ]] || rm -rf "$DEST/build"
echo "built in $(( $(date +%s) - start )) s: $DEST/bin/zenoh-bridge-ros2dds"
"$DEST/bin/zenoh-bridge-ros2dds" --version
