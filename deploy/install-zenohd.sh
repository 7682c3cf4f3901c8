#!/usr/bin/env bash
# zenohd 1.10.2 (the router matching the workspace's zenoh 1.10) into <dir>/bin/zenohd
# (default .deps/zenohd), built once with `cargo install` and kept; idempotent.
#
# Only the transports and authentication handsync uses (tcp, tls, user/password), built for
# build time rather than speed: cargo's dev profile without debug info (measured: ~340 s of
# CPU, 7 min wall on 2 shared cores). A router of a handful of services moves little data;
# ZENOHD_RELEASE=1 builds an optimised one (opt-level 3, no LTO) for production instead.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
dir="${1:-$repo/.deps/zenohd}"
version="1.10.2"
bin="$dir/bin/zenohd"
if [ -x "$bin" ] && "$bin" --version 2>/dev/null | grep -q "v$version"; then
    exit 0
fi
t0=$(date +%s)
mkdir -p "$dir"
profile=(--debug)
[ "${ZENOHD_RELEASE:-0}" = 1 ] && profile=()
CARGO_PROFILE_DEV_DEBUG=0 CARGO_PROFILE_RELEASE_LTO=false \
    cargo install zenohd --version "=$version" --locked --quiet "${profile[@]}" \
    --no-default-features --features zenoh/transport_tcp,zenoh/transport_tls,zenoh/auth_usrpwd \
    --root "$dir" --target-dir "$dir/build"
rm -rf "$dir/build"
echo "zenohd $version built into $dir in $(($(date +%s) - t0)) s"
