#!/usr/bin/env bash
# Builds one libFuzzer target (build-fuzz/, clang, -fsanitize=fuzzer,address,undefined) and runs
# it for SECONDS on a scratch copy of its seed corpus fuzz/corpus/TARGET/ (the committed corpus is
# never written). New crash / timeout / OOM inputs are left in build-fuzz/findings/TARGET/.
#   bash scripts/fuzz.sh fuzz_bop_scene 60
#   bash scripts/fuzz.sh fuzz_bop_scene 0 < crash-file     (0 s: replay one input from stdin)
# Targets: fuzz_models_info fuzz_bop_scene fuzz_mesh_ply fuzz_mesh_obj fuzz_ycb_meta fuzz_image
#          fuzz_scene_config fuzz_experiment_config. Extra arguments go to libFuzzer (e.g. -jobs=2,
#          -dict=...).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TARGET="${1:?usage: fuzz.sh TARGET SECONDS [libFuzzer flags]}"
SECONDS_TO_RUN="${2:?usage: fuzz.sh TARGET SECONDS [libFuzzer flags]}"
shift 2
BUILD_DIR="${BUILD_DIR:-$ROOT/build-fuzz}"
source "$ROOT/scripts/common.sh"  # symfm6d_torch_cmake_args
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ is not installed (apt-get install clang)"; exit 2; }
[ -d "$ROOT/fuzz/corpus/$TARGET" ] || { echo "fuzz.sh: no corpus fuzz/corpus/$TARGET"; exit 2; }

cd "$ROOT"
if [ ! -f "$BUILD_DIR/build.ninja" ]; then
  cmake -G Ninja -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER=clang++ -DSYMFM6D_BUILD_FUZZERS=ON -DSYMFM6D_BUILD_TESTS=OFF \
    -DSYMFM6D_BUILD_APPS=OFF $(symfm6d_torch_cmake_args)
fi
cmake --build "$BUILD_DIR" -j "${JOBS:-2}" --target "$TARGET"
BIN="$BUILD_DIR/fuzz/$TARGET"

# Debian's assimp 5.2 leaks an aiMesh inside its PLY loader on some malformed files (no symfm6d
# frame in the report): leak detection is off for the mesh targets only.
leak_flags=()
leaks=1
case "$TARGET" in fuzz_mesh_*) leak_flags=(-detect_leaks=0) leaks=0 ;; esac
export ASAN_OPTIONS="${ASAN_OPTIONS:-halt_on_error=1:detect_leaks=$leaks}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"

if [ "$SECONDS_TO_RUN" = 0 ]; then
  input="$(mktemp)"; cat > "$input"; "$BIN" "${leak_flags[@]}" "$@" "$input"; rm -f "$input"; exit 0
fi

work="$(mktemp -d "${TMPDIR:-/tmp}/symfm6d_fuzz_$TARGET.XXXXXX")"
findings="$BUILD_DIR/findings/$TARGET"
mkdir -p "$work/corpus" "$findings"
count_findings() { ls "$findings" | grep -cE '^(crash|timeout|oom|leak|slow-unit)-' || true; }
before=$(count_findings)
cp "$ROOT/fuzz/corpus/$TARGET/"* "$work/corpus/"
log="$work/fuzz.log"
set +e
"$BIN" -max_total_time="$SECONDS_TO_RUN" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
  -print_final_stats=1 -artifact_prefix="$findings/" "${leak_flags[@]}" "$@" "$work/corpus" 2>&1 | tee "$log" | \
  grep -E '^(#[0-9]+[[:space:]]+(INITED|DONE)|==[0-9]+==|SUMMARY|stat::number_of_executed_units|artifact_prefix|Test unit written)' 
status=${PIPESTATUS[0]}
set -e
executions=$(grep -oE 'stat::number_of_executed_units: [0-9]+' "$log" | head -1 | grep -oE '[0-9]+$' || true)
crashes=$(($(count_findings) - before))
echo "[fuzz] $TARGET: ${executions:-?} executions in ${SECONDS_TO_RUN} s, exit status $status," \
     "$crashes new finding(s) in $findings/ (log: $log)"
exit "$status"
