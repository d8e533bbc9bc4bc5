#!/usr/bin/env bash
# The GPU check, for a CUDA machine that has PyTorch (with CUDA), CMake and a C++17 compiler but
# no package manager. Everything else comes with the working tree: run scripts/gpu_bundle.sh on
# a Debian 12 machine first (it unpacks the Debian packages symfm6d needs into gpu_bundle/).
#
#   bash scripts/gpu_check.sh [BUNDLE_DIR]     (default: gpu_bundle/; about 5-8 minutes)
#
# 1. builds symfm6d against the LibTorch inside that PyTorch (torch.utils.cmake_prefix_path),
#    only the targets below, in build-gpu/ (Release, Ninja when present);
# 2. runs the CUDA tests (ctest -R CUDA: the *_CUDA gtests, which skip without a GPU);
# 3. times the paper configuration's forward pass for 1 and 3 views and one training step with
#    symfm6d_bench on cuda, and prints one short table.
# The whole run is bounded by TIME_LIMIT_S (default 480 s): each phase gets what is left.
# Gloo is left out (SYMFM6D_WITH_GLOO=OFF): Debian's gloo headers need not match the gloo that
# PyTorch was built with; NCCL is built in when the wheel's nvidia-nccl headers are found.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUNDLE="${1:-$ROOT/gpu_bundle}"
BUILD_DIR="${BUILD_DIR:-$ROOT/build-gpu}"
TIME_LIMIT_S="${TIME_LIMIT_S:-480}"
PYTHON="${PYTHON:-python3}"
start=$SECONDS
left() { echo $((TIME_LIMIT_S - (SECONDS - start))); }

[ -f "$BUNDLE/env.sh" ] || { echo "error: $BUNDLE/env.sh not found: run scripts/gpu_bundle.sh on a Debian 12 machine and bring $BUNDLE along" >&2; exit 1; }
# shellcheck source=/dev/null
source "$BUNDLE/env.sh"

read -r TORCH_PREFIX TORCH_VERSION TORCH_CUDA TORCH_ABI CUDA_OK NCCL_INC < <("$PYTHON" - << 'EOF'
import os, torch
nccl = ""
try:
    import nvidia.nccl, glob
    for base in nvidia.nccl.__path__:
        if glob.glob(os.path.join(base, "include", "nccl.h")):
            nccl = os.path.join(base, "include")
except Exception:
    pass
print(torch.utils.cmake_prefix_path, torch.__version__, torch.version.cuda or "none",
      int(torch._C._GLIBCXX_USE_CXX11_ABI), int(torch.cuda.is_available()), nccl or "-")
EOF
)
echo "[gpu_check] PyTorch $TORCH_VERSION, CUDA $TORCH_CUDA, cxx11 ABI $TORCH_ABI, GPU available $CUDA_OK"
[ "$TORCH_CUDA" != none ] || { echo "error: this PyTorch has no CUDA" >&2; exit 1; }
[ "$CUDA_OK" = 1 ] || { echo "error: PyTorch sees no GPU (torch.cuda.is_available() is False)" >&2; exit 1; }
if [ "$TORCH_ABI" != 1 ]; then
  echo "error: this PyTorch's LibTorch uses the pre-C++11 std::string ABI (_GLIBCXX_USE_CXX11_ABI=0);" \
    "the bundle's Debian libraries (OpenCV, yaml-cpp, spdlog, assimp) use the C++11 ABI and cannot" \
    "link with it. Use a PyTorch built with the C++11 ABI, or the cxx11-ABI LibTorch archive of" \
    "the same version (set TORCH_PREFIX_OVERRIDE to its share/cmake)." >&2
  [ -n "${TORCH_PREFIX_OVERRIDE:-}" ] || exit 1
fi
TORCH_PREFIX="${TORCH_PREFIX_OVERRIDE:-$TORCH_PREFIX}"
# The wheel's CUDA runtime libraries (nvidia-* packages) are found next to torch by its RPATHs.
TORCH_LIB="$(cd "$TORCH_PREFIX/../../lib" 2> /dev/null && pwd || true)"
export LD_LIBRARY_PATH="${TORCH_LIB:+$TORCH_LIB:}$LD_LIBRARY_PATH"

generator=()
command -v ninja > /dev/null && generator=(-G Ninja)
nccl_args=()
[ "$NCCL_INC" != - ] && nccl_args=(-DSYMFM6D_NCCL_INCLUDE_DIR="$NCCL_INC")
jobs="${JOBS:-$(nproc)}"
# About 2 GiB per torch translation unit.
mem_jobs=$(($(awk '/MemAvailable/{print $2}' /proc/meminfo) / 2000000))
[ "$mem_jobs" -ge 1 ] && [ "$mem_jobs" -lt "$jobs" ] && jobs=$mem_jobs

echo "[gpu_check] configure + build ($jobs jobs, $(left) s left)"
cmake "${generator[@]}" -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$TORCH_PREFIX;$SYMFM6D_BUNDLE_PREFIX" \
  -DCMAKE_LIBRARY_ARCHITECTURE=x86_64-linux-gnu -DSYMFM6D_WITH_GLOO=OFF "${nccl_args[@]}" \
  > "$BUILD_DIR.configure.log" 2>&1 || { tail -40 "$BUILD_DIR.configure.log"; exit 1; }
# The binaries with CUDA tests, and the benchmark.
TARGETS=(symfm6d_bench symfm6d_tensor_tests symfm6d_models_tests symfm6d_data_tests)
timeout "$(left)" cmake --build "$BUILD_DIR" -j "$jobs" --target "${TARGETS[@]}" \
  > "$BUILD_DIR.build.log" 2>&1 || { tail -40 "$BUILD_DIR.build.log"; echo "error: build failed or ran out of time ($BUILD_DIR.build.log)" >&2; exit 1; }
build_s=$((SECONDS - start))

echo "[gpu_check] CUDA tests ($(left) s left)"
tests_ok=FAILED
if timeout "$(left)" ctest --test-dir "$BUILD_DIR" -R CUDA --output-on-failure > "$BUILD_DIR.ctest.log" 2>&1; then
  tests_ok=passed
fi
tests_line=$(grep -E "tests passed|tests failed" "$BUILD_DIR.ctest.log" | tail -1 || echo "no CUDA tests ran")

echo "[gpu_check] timing ($(left) s left)"
json="$BUILD_DIR/gpu_bench.json"
# The benchmark's own flags decide what it times: forward passes (eval path, BN folded) of the
# paper configuration for 1 and 3 views and a training step, on cuda, with synchronisation.
timeout "$(left)" "$BUILD_DIR/apps/symfm6d_bench" --device cuda ${GPU_BENCH_FLAGS:-} \
  --json "$json" > "$BUILD_DIR.bench.log" 2>&1 || { tail -20 "$BUILD_DIR.bench.log"; echo "error: symfm6d_bench --device cuda failed" >&2; }

echo
echo "symfm6d GPU check, $(date -u +%Y-%m-%d), $(nvidia-smi --query-gpu=name --format=csv,noheader 2> /dev/null | head -1), PyTorch $TORCH_VERSION (CUDA $TORCH_CUDA)"
echo
echo "| what | result |"
echo "|---|---|"
echo "| build (configure + ${#TARGETS[@]} targets) | ${build_s} s |"
echo "| ctest -R CUDA | $tests_ok: $tests_line |"
if [ -f "$json" ]; then
  "$PYTHON" - "$json" << 'EOF'
import json, sys
for r in json.load(open(sys.argv[1]))["results"]:
    name = r["name"]
    if ("paper" in name and ("forward" in name or "train" in name)):
        print(f"| {name} | {r['median_ms']:.1f} ms (p10 {r['p10_ms']:.1f}, p90 {r['p90_ms']:.1f}, {r['runs']} runs) |")
EOF
fi
echo
echo "[gpu_check] done in $((SECONDS - start)) s; logs: $BUILD_DIR.{configure,build,ctest,bench}.log"
[ "$tests_ok" = passed ]
