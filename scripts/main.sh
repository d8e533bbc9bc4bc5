#!/usr/bin/env bash
# The main job on the built-in default: installs missing dependencies, builds, then
#   1. generates a small multi-view benchmark of built-in objects (BOP format, 160x120, FixCam),
#   2. trains the CPU configuration of SyMFM6D on it (configs/train/main.yaml),
#   3. evaluates the best checkpoint on the test scenes (ADD-S / ADD(-S) AUC, < 2 cm),
#   4. runs inference on one test scene, and writes out/main/report.md with the table, the
#      training curves, the accuracy curves and pose overlays.
# About 33 minutes on a 2-core machine after the build (0.9 s per training step, 2026-12-24).
#   bash scripts/main.sh [extra symfm6d_train flags, e.g. --set train.epochs=2]
# Environment: OUT (default out/main), SCENES_TRAIN/SCENES_VAL/SCENES_TEST, OBJECTS.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
symfm6d_install_and_build
cd "$SYMFM6D_ROOT"
OUT="${OUT:-out/main}"
BIN="$BUILD_DIR/apps"
# Nine built-in YCB-like objects, four of them symmetric (13 bowl, 16 wood block, 19 clamp,
# 21 foam brick), the others not (cans and a box with labels, a banana, a mug with a handle).
OBJECTS="${OBJECTS:-1,2,5,10,13,14,16,19,21}"
SCENES_TRAIN="${SCENES_TRAIN:-500}"
SCENES_VAL="${SCENES_VAL:-10}"
SCENES_TEST="${SCENES_TEST:-20}"
start=$SECONDS
stamp() { echo "[main] $1 ($((SECONDS - start)) s)"; }

# A configuration that cannot work (extra flags included) stops here, before anything is made.
"$BIN/symfm6d_train" --config configs/train/main.yaml --check-config "$@"

GEN=("$BIN/symfm6d_generate" --config configs/generate/main.yaml --objects "$OBJECTS"
     --out "$OUT/data")
"${GEN[@]}" --split train --scenes "$SCENES_TRAIN" --seed 0
"${GEN[@]}" --split val --scenes "$SCENES_VAL" --seed 1000
"${GEN[@]}" --split test --scenes "$SCENES_TEST" --seed 2000
stamp "generated $SCENES_TRAIN + $SCENES_VAL + $SCENES_TEST scenes in $OUT/data"

RUN="$OUT/run"
TRAIN=("$BIN/symfm6d_train" --config configs/train/main.yaml --set "data.dataset=$OUT/data"
       --run-dir "$RUN")
if [ -f "$RUN/last.pt" ]; then
  "${TRAIN[@]}" --resume "$@"  # An interrupted main job continues where it stopped.
else
  "${TRAIN[@]}" "$@"
fi
stamp "trained ($RUN)"

CKPT="$RUN/best.pt"
[ -f "$CKPT" ] || CKPT="$RUN/last.pt"
"$BIN/symfm6d_eval" --config "$RUN/config.yaml" --checkpoint "$CKPT" --out "$OUT/eval"
# The same poses refined by point-to-point ICP on their segmented points (eval.icp), reported
# beside the network's own.
"$BIN/symfm6d_eval" --config "$RUN/config.yaml" --checkpoint "$CKPT" --out "$OUT/eval_icp" \
  --set eval.icp=true eval.overlays=0
"$BIN/symfm6d_infer" --config "$RUN/config.yaml" --checkpoint "$CKPT" --dataset "$OUT/data" \
  --split test --scene 0 --images 0,1,2 --out "$OUT/infer"
stamp "evaluated ($OUT/eval)"

python_free_json() {  # key path → value, with the JSON parser every Debian has: none needed.
  grep -o "\"$1\": *[-0-9.e+]*" "$2" | head -1 | sed 's/.*: *//'
}
{
  echo "# symfm6d main job report"
  echo
  echo "$(date -u +%Y-%m-%d), $(nproc) cores ($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)),"
  echo "total $(((SECONDS - start) / 60)) min after the build. Objects: $OBJECTS;"
  echo "scenes: $SCENES_TRAIN train, $SCENES_VAL validation, $SCENES_TEST test (3 views each)."
  echo
  echo "## Test metrics (best checkpoint, 3 views fused)"
  echo
  cat "$OUT/eval/metrics.md"
  echo
  printf 'Per group of 3 views: forward pass %.2f s, pose stage %.1f ms per object.\n' \
    "$(python_free_json per_group_forward_s "$OUT/eval/metrics.json")" \
    "$(awk "BEGIN { print 1000 * $(python_free_json per_object_pose_s "$OUT/eval/metrics.json") }")"
  echo
  echo "## Test metrics with ICP refinement (eval.icp: true)"
  echo
  cat "$OUT/eval_icp/metrics.md"
  echo
  printf 'Pose stage with ICP: %.1f ms per object.\n' \
    "$(awk "BEGIN { print 1000 * $(python_free_json per_object_pose_s "$OUT/eval_icp/metrics.json") }")"
  echo
  echo "## Pictures"
  echo
  echo "- scenes: ![preview](data/preview.png)"
  echo "- training curves: ![curves](run/curves.png)"
  echo "- accuracy-threshold curves: ![auc](eval/auc.png)"
  for f in "$OUT"/eval/overlays/*.png; do
    echo "- overlay $(basename "$f"): ![overlay](eval/overlays/$(basename "$f"))"
  done
} > "$OUT/report.md.tmp"
mv "$OUT/report.md.tmp" "$OUT/report.md"
stamp "report: $OUT/report.md"
