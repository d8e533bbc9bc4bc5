#!/usr/bin/env bash
# Ablations of the paper's claims on the main job's generated benchmark, CPU configuration:
#   A  symmetry-aware loss on, 3 views, exact camera poses      (the main job's run, reused)
#   B  symmetry-aware loss off, 3 views                          (trained here)
#   C  symmetry-aware loss on, 1 view                            (trained here, same epochs)
#   D  run A evaluated with noisy camera poses (2 deg, 1 cm per view 1..)   (no training)
#   E  run A evaluated with ICP refinement of every pose                     (no training)
# Each evaluation uses the test split; C is scored per single view (every image a sample).
# Writes OUT/ablations.md: one table with ADD-S / ADD(-S) AUC for all objects, for the
# symmetric and the non-symmetric ones. Run scripts/main.sh first (it makes the data and run A).
#   bash scripts/ablations.sh [extra symfm6d_train flags for B and C]
# About 30 minutes on a 2-core machine.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
symfm6d_install_and_build
cd "$SYMFM6D_ROOT"
OUT="${OUT:-out/main}"
BIN="$BUILD_DIR/apps"
[ -f "$OUT/run/config.yaml" ] || { echo "error: run scripts/main.sh first ($OUT/run)" >&2; exit 1; }
ckpt() { if [ -f "$1/best.pt" ]; then echo "$1/best.pt"; else echo "$1/last.pt"; fi; }

train() {  # NAME, then --set overrides
  local name=$1
  shift
  local run="$OUT/ablation_$name"
  if [ -f "$run/summary.json" ]; then return; fi  # Finished earlier.
  local resume=()
  [ -f "$run/last.pt" ] && resume=(--resume)
  "$BIN/symfm6d_train" --config configs/train/main.yaml --set "data.dataset=$OUT/data" \
    --run-dir "$run" "${resume[@]}" "$@" "${EXTRA[@]}"
}
evaluate() {  # NAME RUN_DIR, then --set overrides
  local name=$1 run=$2
  shift 2
  "$BIN/symfm6d_eval" --config "$run/config.yaml" --checkpoint "$(ckpt "$run")" \
    --out "$OUT/ablation_eval_$name" --no-progress "$@" > /dev/null
}
EXTRA=("$@")
train nosym --set loss.symmetry_aware=false
train 1view --set data.num_views=1
evaluate A "$OUT/run"
evaluate B "$OUT/ablation_nosym"
evaluate C "$OUT/ablation_1view"
evaluate D "$OUT/run" --set data.camera_noise_rotation_deg=2 data.camera_noise_translation_m=0.01
evaluate E "$OUT/run" --set eval.icp=true

# One row per variant from the evaluations' metrics.csv: pooled AUCs, and the mean over the
# symmetric / non-symmetric classes.
row() {  # LABEL NAME
  awk -F, -v label="$1" '
    NR == 1 { next }
    $1 == "all" { all_adds = $5; all_add = $6; n = $4; next }
    $1 == "mean" { next }
    $3 == "true" || $3 == "1" { sa += $5; sn++; next }
    { na += $6; nn++ }
    END { printf "| %s | %d | %.2f | %.2f | %.2f | %.2f |\n", label, n, all_adds, all_add,
          sn ? sa / sn : 0, nn ? na / nn : 0 }' "$OUT/ablation_eval_$2/metrics.csv"
}
{
  echo "# Ablations ($(date -u +%Y-%m-%d), $(nproc) cores, CPU configuration, configs/train/main.yaml)"
  echo
  echo "| variant | objects | ADD-S AUC (all) | ADD(-S) AUC (all) | ADD-S AUC, symmetric classes (mean) | ADD AUC, other classes (mean) |"
  echo "|:--|--:|--:|--:|--:|--:|"
  row "A: symmetry-aware loss, 3 views, exact camera poses" A
  row "B: plain keypoint loss, 3 views" B
  row "C: symmetry-aware loss, 1 view" C
  row "D: A with noisy camera poses (2°, 1 cm) at test time" D
  row "E: A with ICP refinement (eval.icp)" E
} > "$OUT/ablations.md.tmp"
mv "$OUT/ablations.md.tmp" "$OUT/ablations.md"
cat "$OUT/ablations.md"
