#!/usr/bin/env bash
# Job wall time with 1 vs 2 segmenter worker processes on this machine (loopback bus).
# Each worker runs one trial at a time (--threads 1 --slots-per-worker 1), so "2 workers"
# uses two cores. Usage: bench/workers.sh [BIN] [TRIALS] [ITERATIONS]
#   BIN defaults to target/release/handsync-segmenter (CARGO_TARGET_DIR honoured).
set -euo pipefail
BIN=${1:-${CARGO_TARGET_DIR:-target}/release/handsync-segmenter}
TRIALS=${2:-8}
ITERS=${3:-400}
PA=$((20000 + RANDOM % 20000)); PB=$((PA + 1))
EA=tcp/127.0.0.1:$PA; EB=tcp/127.0.0.1:$PB
PLANS=$(mktemp -d)
export HANDSYNC_ZENOH_LISTEN= HANDSYNC_ZENOH_CONNECT= HANDSYNC_ZENOH_MULTICAST=false RUST_LOG=${RUST_LOG:-warn}
W="--threads 1 --slots-per-worker 1 --plans-dir $PLANS"
JOB="--demo synthetic --demos 3 --cycles 4 --trials $TRIALS --iterations $ITERS --seed 1"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$PLANS"; }
trap cleanup EXIT
run() { # $1 = label, rest = connect args
  local label=$1; shift
  local t0=$(date +%s.%N)
  "$BIN" submit $JOB --job-id "bench-$label-$$" "$@" >/dev/null
  local t1=$(date +%s.%N)
  python3 -c "print('$label: job of $TRIALS trials x $ITERS sweeps: %.2f s wall' % ($t1 - $t0))"
}
"$BIN" serve --instance wa --listen $EA $W & pids+=($!)
sleep 2
run "1-worker" --connect $EA
"$BIN" serve --instance wb --listen $EB --connect $EA $W & pids+=($!)
sleep 2
run "2-workers" --connect $EA --connect $EB
kill "${pids[1]}"; wait "${pids[1]}" 2>/dev/null || true
sleep 1
run "1-worker-again" --connect $EA
