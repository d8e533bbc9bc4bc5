#!/usr/bin/env bash
# Training throughput of data-parallel training on this machine, CPU configuration
# (configs/train/main.yaml: configs/model/cpu_small.yaml, 3 views of 160x120, 1,024 points per
# view), the same global batch of 2 samples per step in both layouts:
#   A  1 process  x 2 torch threads, train.batch_size=2
#   B  2 processes x 1 torch thread (symfm6d_train --nproc 2, Gloo on loopback), batch 1 each
# Each run trains STEPS optimiser steps (SGD, constant lr, no validation) and its summary.json
# gives samples/s over the step time (data, forward, backward, communication, optimiser), the
# all-reduce of every gradient bucket done blocking (ms) and what of it the backward pass did not
# hide (ms per step). A and B alternate REPEATS times; the table gives medians and the load
# average before every run (other jobs on the machine slow both alike, measure when it is low).
#   BUILD_DIR=build-dev STEPS=6 REPEATS=3 WORKERS=1 bash scripts/bench_distributed.sh
# Uses the binaries in $BUILD_DIR (build them first: symfm6d_generate symfm6d_train).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$ROOT/build}"
BIN="$BUILD_DIR/apps"
STEPS="${STEPS:-6}"
REPEATS="${REPEATS:-3}"
WORKERS="${WORKERS:-1}"
OUT="${OUT:-$(mktemp -d /tmp/symfm6d_bench_distributed.XXXXXX)}"
mkdir -p "$OUT"
for app in symfm6d_generate symfm6d_train; do
  [ -x "$BIN/$app" ] || { echo "error: $BIN/$app is missing (build it first)" >&2; exit 1; }
done
cd "$ROOT"

# Enough samples for every run: STEPS steps of 2 samples within one epoch.
scenes=$((2 * STEPS + 2))
if [ ! -f "$OUT/data/.complete" ]; then
  "$BIN/symfm6d_generate" --config configs/generate/main.yaml --scenes "$scenes" --split train \
    --threads 2 --out "$OUT/data" > "$OUT/generate.log" 2>&1
  touch "$OUT/data/.complete"
fi

common=(--config configs/train/main.yaml --no-progress
  --set "data.dataset=$OUT/data" "data.workers=$WORKERS" train.epochs=1 "train.max_steps=$STEPS"
  train.schedule=constant train.optimizer=sgd train.lr=0.01 train.clip_grad_norm=0
  "data.val_split=none")

run() {  # NAME REPEAT, then flags
  local name=$1 repeat=$2
  shift 2
  local dir="$OUT/$name.$repeat"
  rm -rf "$dir"
  local load
  load=$(cut -d' ' -f1-3 /proc/loadavg)
  "$BIN/symfm6d_train" "${common[@]}" --run-dir "$dir" "$@" > "$OUT/$name.$repeat.log" 2>&1 || {
    echo "error: run $name.$repeat failed, see $OUT/$name.$repeat.log" >&2
    tail -5 "$OUT/$name.$repeat.log" >&2
    exit 1
  }
  python3 - "$dir/summary.json" "$name" "$load" >> "$OUT/runs.tsv" << 'EOF'
import json, sys
s = json.load(open(sys.argv[1]))
d, t = s["distributed"], s["throughput"]
row = [sys.argv[2], d["world_size"], d["threads_per_process"], t["steps"], t["samples_per_s"],
       t["step_seconds"] / t["steps"], d["allreduce_ms"], d["allreduce_wait_ms_per_step"],
       d["gradient_mib"], sys.argv[3]]
print("\t".join(str(x) for x in row))
EOF
}

: > "$OUT/runs.tsv"
for repeat in $(seq 1 "$REPEATS"); do
  run A "$repeat" --set train.threads=2 train.batch_size=2
  run B "$repeat" --nproc 2 --set train.threads=1 train.batch_size=1
done

echo "symfm6d data-parallel training, $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo |
  cut -d: -f2 | sed 's/^ //')), $(date -u +%Y-%m-%d), $STEPS steps of 2 samples per run, $REPEATS runs each"
echo
python3 - "$OUT/runs.tsv" << 'EOF'
import statistics, sys
rows = [line.rstrip("\n").split("\t") for line in open(sys.argv[1]) if line.strip()]
print("| layout | processes x threads | samples/s | s/step | all-reduce blocking ms | left after overlap ms/step | gradients MiB | load avg (1 min) per run |")
print("|---|---|---|---|---|---|---|---|")
for name, label in (("A", "1 x 2, batch 2"), ("B", "2 x 1, batch 1 each")):
    mine = [r for r in rows if r[0] == name]
    med = lambda i: statistics.median(float(r[i]) for r in mine)
    comm = (f"{med(6):.1f} | {med(7):.1f} | {med(8):.1f}" if name == "B" else "- | - | -")
    loads = ", ".join(r[9].split()[0] for r in mine)
    print(f"| {name} | {label} | {med(4):.3f} | {med(5):.2f} | {comm} | {loads} |")
EOF
echo
echo "runs: $OUT (runs.tsv, logs)"
