#!/usr/bin/env bash
# The paper's three questions, answered by paired experiments on a benchmark built for them:
#   (a) symmetry-aware keypoint loss (A) against the plain loss on the annotated pose (B)
#   (b) 3 views fused (A) against 1 view (C), at equal optimiser steps
#   (c) exact camera poses at test time (A) against noisy ones (A evaluated with 2 deg and 1 cm
#       of noise on the poses of views 1 and 2)
#
# Benchmark (configs/generate/ablations.yaml, OUT/data): physics clutter of 7-9 of ten built-in
# objects, five of them symmetric and of different colours (13 red bowl, 16 brown wood block,
# 19 clamp, 23 blue-green plain box, 24 grey hex prism), so that averaged keypoints collapse and
# single views miss occluded objects.
#
# Protocol (eval/paired.h): SEEDS seeds per arm; seed s of every arm shares the initialisation
# and the loader's seed (--seed s). Every arm trains exactly STEPS optimiser steps (train.max_steps,
# cosine schedule over those steps) and its final checkpoint (last.pt, precise batch norm) is
# evaluated; no checkpoint is picked on validation data. Every evaluation scores one common list
# of objects: those of A's first seed (exact poses, 3 views, eval.min_object_points), written to
# OUT/objects.csv; the 1-view arm sees view 0 of the same groups, and a miss is an infinite error.
# symfm6d_compare then gives per question the paired difference of the AUCs with a bootstrap
# interval over objects, the per-seed differences, symmetric and non-symmetric objects apart, a
# plot and the decision rule's verdict.
#
# Writes OUT/ablations.md (all three questions), OUT/compare_{symmetry,views,noise}/ (compare.md,
# compare.json, compare.png), OUT/arms/ (runs) and OUT/evals/. Each step is resumable: rerun the
# script and finished trainings and evaluations are kept, an interrupted training resumes.
#   bash scripts/ablations.sh [extra symfm6d_train flags for every arm, e.g. for a quick check]
# About 2.5 hours on a 2-core machine with the defaults (SEEDS=3, STEPS=500, 150 training and 40
# test scenes). Environment: OUT (out/ablations), SEEDS, STEPS, SCENES_TRAIN, SCENES_TEST,
# OBJECTS, RESAMPLES (2000).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
symfm6d_install_and_build
cd "$SYMFM6D_ROOT"
OUT="${OUT:-out/ablations}"
BIN="$BUILD_DIR/apps"
SEEDS="${SEEDS:-3}"
STEPS="${STEPS:-500}"
SCENES_TRAIN="${SCENES_TRAIN:-150}"
SCENES_TEST="${SCENES_TEST:-40}"
RESAMPLES="${RESAMPLES:-2000}"
OBJECTS="${OBJECTS:-1,2,5,10,14,13,16,19,23,24}"
start=$SECONDS
stamp() { echo "[ablations] $1 ($((SECONDS - start)) s)"; }
[ "$SEEDS" -ge 1 ] && [ "$STEPS" -ge 1 ] || { echo "error: SEEDS and STEPS must be >= 1" >&2; exit 1; }

GEN=("$BIN/symfm6d_generate" --config configs/generate/ablations.yaml --extras --objects "$OBJECTS"
     --out "$OUT/data")
"${GEN[@]}" --split train --scenes "$SCENES_TRAIN" --seed 0
"${GEN[@]}" --split test --scenes "$SCENES_TEST" --seed 5000
stamp "benchmark: $SCENES_TRAIN training and $SCENES_TEST test scenes in $OUT/data"

# Ids 23 and 24 need 25 classes; no validation split (the final checkpoint is evaluated).
COMMON=(--set "data.dataset=$OUT/data" model.n_classes=25 data.val_split=none train.epochs=1000
        "train.max_steps=$STEPS")

train() {  # ARM SEED, then --set overrides
  local run="$OUT/arms/$1_seed$2"
  local seed=$2
  shift 2
  if [ -f "$run/summary.json" ]; then return; fi  # Finished earlier.
  local resume=()
  [ -f "$run/last.pt" ] && resume=(--resume)
  "$BIN/symfm6d_train" --config configs/train/main.yaml "${COMMON[@]}" "$@" "${EXTRA[@]}" \
    --seed "$seed" --run-dir "$run" "${resume[@]}" --no-progress
}
evaluate() {  # NAME RUN, then --set overrides
  local out="$OUT/evals/$1" run=$2
  shift 2
  if [ -f "$out/instances.csv" ] && [ -f "$out/metrics.json" ]; then return; fi
  rm -rf "$out.tmp"
  "$BIN/symfm6d_eval" --config "$run/config.yaml" --checkpoint "$run/last.pt" --out "$out.tmp" \
    --no-progress --set eval.overlays=0 "$@" > /dev/null
  rm -rf "$out"
  mv "$out.tmp" "$out"
}

EXTRA=("$@")
for seed in $(seq 1 "$SEEDS"); do
  train A "$seed"
  stamp "A (symmetry-aware loss, 3 views) seed $seed trained"
  if [ ! -f "$OUT/objects.csv" ]; then
    evaluate A_seed1 "$OUT/arms/A_seed1"
    cp "$OUT/evals/A_seed1/instances.csv" "$OUT/objects.csv.tmp"
    cp "$OUT/evals/A_seed1/groups.json" "$OUT/groups.json.tmp"
    mv "$OUT/groups.json.tmp" "$OUT/groups.json"
    mv "$OUT/objects.csv.tmp" "$OUT/objects.csv"
  fi
  train B "$seed" --set loss.symmetry_aware=false
  stamp "B (plain keypoint loss) seed $seed trained"
  train C "$seed" --set data.num_views=1
  stamp "C (1 view) seed $seed trained"
done

LIST=(--set "eval.instances_file=$OUT/objects.csv" "data.groups_file=$OUT/groups.json")
for seed in $(seq 1 "$SEEDS"); do
  evaluate "A_seed$seed" "$OUT/arms/A_seed$seed" "${LIST[@]}"
  evaluate "B_seed$seed" "$OUT/arms/B_seed$seed" "${LIST[@]}"
  evaluate "C_seed$seed" "$OUT/arms/C_seed$seed" "${LIST[@]}"
  evaluate "A_noisy_seed$seed" "$OUT/arms/A_seed$seed" "${LIST[@]}" \
    --set data.camera_noise_rotation_deg=2 data.camera_noise_translation_m=0.01
done
stamp "evaluated every arm on the $(($(wc -l < "$OUT/objects.csv") - 1)) objects of $OUT/objects.csv"

files() {  # ARM: its instances.csv of every seed, comma-separated
  local list=""
  for seed in $(seq 1 "$SEEDS"); do list="$list${list:+,}$OUT/evals/$1_seed$seed/instances.csv"; done
  echo "$list"
}
compare() {  # NAME ARM_A LABEL_A ARM_B LABEL_B TITLE
  "$BIN/symfm6d_compare" --a "$(files "$2")" --label-a "$3" --b "$(files "$4")" --label-b "$5" \
    --title "$6" --resamples "$RESAMPLES" --out "$OUT/compare_$1" > /dev/null
}
compare symmetry A "symmetry-aware keypoint loss" B "plain keypoint loss" \
  "(a) Does the symmetry-aware keypoint loss help?"
compare views A "3 views fused" C "view 0 alone" "(b) Do more views help (equal optimiser steps)?"
compare noise A "exact camera poses" A_noisy "noisy camera poses (2 deg, 1 cm)" \
  "(c) How much do noisy camera poses at test time cost?"
{
  echo "# Ablations: the paper's three questions"
  echo
  echo "$(date -u +%Y-%m-%d), $(nproc) cores, $(((SECONDS - start) / 60)) min in this invocation."
  echo "Objects $OBJECTS (configs/generate/ablations.yaml); $SCENES_TRAIN training and"
  echo "$SCENES_TEST test scenes; $SEEDS paired seeds per arm; $STEPS optimiser steps per arm;"
  echo "final checkpoints; configs/train/main.yaml with model.n_classes=25. Protocol: the header"
  echo "of scripts/ablations.sh. B − A is the variant minus the baseline, in AUC points."
  for name in symmetry views noise; do
    echo
    sed 's/^# /## /' "$OUT/compare_$name/compare.md"
    echo
    echo "![$name](compare_$name/compare.png)"
  done
} > "$OUT/ablations.md.tmp"
mv "$OUT/ablations.md.tmp" "$OUT/ablations.md"
cat "$OUT/ablations.md"
stamp "wrote $OUT/ablations.md"
