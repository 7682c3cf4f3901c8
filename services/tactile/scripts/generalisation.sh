#!/usr/bin/env bash
# The generalisation table of services/tactile/README.md (issue 19): each training choice ->
# mean test error on random 75/25 splits and on blocked (contiguous) 75/25 splits of the real
# BioTac recording, $FOLDS folds each (default 5), from `handsync-tactile train --report-json`.
#
#   cargo build --release -p handsync-tactile
#   services/tactile/scripts/generalisation.sh [CHOICE ...]     # from the repository root
#
# Runs one training at a time (20 s to 4 min each on the 2-core VM, ≈ 45 min in all, one
# libtorch thread: `train --threads 1` is the default); prints a markdown table and keeps
# each run's report under $OUT (default /tmp/tactile-generalisation). CHOICE names pick rows;
# REUSE=1 builds the table from reports already under $OUT.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
bin="${HANDSYNC_TACTILE_BIN:-${CARGO_TARGET_DIR:-${repo}/target}/release/handsync-tactile}"
data="${DATA:-${repo}/../shared/data/biotac/trial1.csv}"
out="${OUT:-/tmp/tactile-generalisation}"
folds="${FOLDS:-5}"
mkdir -p "${out}"

# name | flags of `train` (on top of --data, --folds, --no-save); --members 1 --epochs 40 is
# the model shipped before issue 19 (the paper's single 2 × 200 network)
choices=(
  "paper-protocol|--members 1 --epochs 40"
  "noise|--members 1 --epochs 40 --noise-std 0.05"
  "drift|--members 1 --epochs 40 --drift-std 5"
  "gain|--members 1 --epochs 40 --gain-std 0.1"
  "retare|--members 1 --epochs 40 --retare"
  "weight-decay-1e-4|--members 1 --epochs 40 --weight-decay 1e-4"
  "weight-decay-1e-3|--members 1 --epochs 40 --weight-decay 1e-3"
  "early-stopping|--members 1 --epochs 40 --validation 0.15"
  "epochs-20|--members 1 --epochs 20"
  "epochs-80|--members 1 --epochs 80"
  "width-50|--members 1 --epochs 40 --layers 2 --width 50"
  "layers-1|--members 1 --epochs 40 --layers 1 --width 200"
  "layers-3|--members 1 --epochs 40 --layers 3 --width 200"
  "ensemble-5|--members 5 --epochs 40"
  "ensemble-5-epochs-80|--members 5 --epochs 80"
  "ensemble-5-width-100-epochs-80|--members 5 --epochs 80 --width 100"
  # per-sample input transforms (issue 19, part 2: invariance to how hard the plate presses),
  # on the shipped settings (one 2 × 200 network, 80 epochs)
  "input-l2|--members 1 --epochs 80 --input l2"
  "input-l2-log-norm|--members 1 --epochs 80 --input l2-log-norm"
  "input-l1|--members 1 --epochs 80 --input l1"
  "input-l1-log-norm|--members 1 --epochs 80 --input l1-log-norm"
  "input-mean-residual|--members 1 --epochs 80 --input mean-residual"
  "input-mean-residual-l2|--members 1 --epochs 80 --input mean-residual-l2"
  # training-only choices: one σ for all inputs; the cosine loss instead of the angle
  "standardise-global|--members 1 --epochs 80 --standardise global"
  "loss-cosine|--members 1 --epochs 80 --loss cosine"
  # more fitting, the one direction that helped before: twice the epochs, a quarter the batch
  "epochs-160|--members 1 --epochs 160"
  "batch-32|--members 1 --epochs 80 --batch 32"
  "epochs-320|--members 1 --epochs 320"
)
if [[ -n "${CHOICES_FILE:-}" ]]; then
  mapfile -t choices < "${CHOICES_FILE}"
fi

selected=("$@")
rows=()
for entry in "${choices[@]}"; do
  name="${entry%%|*}"
  flags="${entry#*|}"
  if [[ ${#selected[@]} -gt 0 && ! " ${selected[*]} " == *" ${name} "* ]]; then
    continue
  fi
  if [[ -n "${REUSE:-}" && -f "${out}/${name}.json" ]]; then
    rows+=("${name}|${flags}")   # REUSE=1: table from the reports already under $OUT
    continue
  fi
  echo "== ${name}: train ${flags}" >&2
  start=$(date +%s)
  # shellcheck disable=SC2086
  "${bin}" train --data "${data}" --folds "${folds}" --no-save --quiet \
    --report-json "${out}/${name}.json" ${flags} > "${out}/${name}.txt"
  echo "   $(( $(date +%s) - start )) s" >&2
  rows+=("${name}|${flags}")
done

python3 - "${out}" "${folds}" "${rows[@]}" <<'PY'
import json, sys
out, folds, rows = sys.argv[1], sys.argv[2], sys.argv[3:]
print("| choice | random-split test mean | blocked-split test mean (fold sd) | command |")
print("|---|---|---|---|")
for row in rows:
    name, flags = row.split("|", 1)
    r = json.load(open(f"{out}/{name}.json"))
    rnd, blk = r["random"], r["blocked"]
    cmd = f"`handsync-tactile train --data ../shared/data/biotac/trial1.csv --folds {folds} {flags}`"
    print(f"| {name} | {rnd['test']['mean']:.2f}° | {blk['test']['mean']:.2f}° "
          f"(± {blk['test_fold_means']['std']:.2f}°) | {cmd} |")
PY
