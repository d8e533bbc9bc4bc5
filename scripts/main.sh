#!/usr/bin/env bash
# The main job on the built-in default: installs missing dependencies, builds, and runs the
# pipeline that exists so far (the pose stage and YCB-Video metrics on simulated votes for the
# 21 YCB-Video classes). Results go to out/main/ (report.md, metrics.json, poses.json).
#   bash scripts/main.sh [extra symfm6d_pose_demo flags]
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
symfm6d_install_and_build
OUT="${OUT:-$SYMFM6D_ROOT/out/main}"
"$BUILD_DIR/apps/symfm6d_pose_demo" --out "$OUT" "$@"
echo "[main] report: $OUT/report.md"
