#!/usr/bin/env bash
# zenohd 1.10.2 (the router matching the workspace's zenoh 1.10) into <dir>/bin/zenohd
# (default .deps/zenohd), built once with `cargo install` and kept; idempotent.
#
# Only the transports and authentication handsync uses (tcp and tls for the plain stack and
# the tests; quic, the hardened stack's links; user/password), built for build time rather
# than speed: cargo's dev profile without debug info (measured: ~340 s of
# CPU, 7 min wall on 2 shared cores). A router of a handful of services moves little data;
# ZENOHD_RELEASE=1 builds an optimised one (opt-level 3, no LTO) for production instead.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
dir="${1:-$repo/.deps/zenohd}"
version="1.10.2"
features="zenoh/transport_tcp,zenoh/transport_tls,zenoh/transport_quic,zenoh/auth_usrpwd"
bin="$dir/bin/zenohd"
# Kept when it is this version built with these features (recorded beside it): a router built
# by an earlier version of this script, without quic, is rebuilt.
if [ -x "$bin" ] && "$bin" --version 2>/dev/null | grep -q "v$version" &&
    [ "$(cat "$dir/features" 2>/dev/null)" = "$features" ]; then
    exit 0
fi
t0=$(date +%s)
mkdir -p "$dir"
profile=(--debug)
[ "${ZENOHD_RELEASE:-0}" = 1 ] && profile=()
CARGO_PROFILE_DEV_DEBUG=0 CARGO_PROFILE_RELEASE_LTO=false \
    cargo install zenohd --version "=$version" --locked --quiet "${profile[@]}" \
    --no-default-features --features "$features" \
    --root "$dir" --target-dir "$dir/build"
rm -rf "$dir/build"
echo "$features" >"$dir/features"
echo "zenohd $version built into $dir in $(($(date +%s) - t0)) s"
