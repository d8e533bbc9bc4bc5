#!/usr/bin/env bash
# The GPU check, for a CUDA machine that has PyTorch (with CUDA), the CUDA toolkit, CMake and a
# C++17 compiler but no package manager. Everything else comes with the working tree: run
# scripts/gpu_bundle.sh on a Debian 12 machine first (it packs the Debian packages symfm6d needs
# into gpu_bundle/prefix.tar.xz).
#
#   bash scripts/gpu_check.sh [BUNDLE_DIR]     (default: gpu_bundle/; about 5-8 minutes)
#
# 0. unpacks BUNDLE_DIR/prefix.tar.xz into BUILD_DIR/bundle (once per archive);
# 1. builds symfm6d against the LibTorch inside that PyTorch (torch.utils.cmake_prefix_path),
#    only the targets below, in build-gpu/ (Release, Ninja when present);
# 2. runs the CUDA tests (ctest -R CUDA: the *_CUDA gtests, which skip without a GPU);
# 3. times the paper configuration's forward pass for 1 and 3 views and one training step with
#    symfm6d_bench on cuda, and prints one short table.
# The whole run is bounded by TIME_LIMIT_S (default 480 s): each phase gets what is left.
# GPU_CHECK_CONFIGURE_ONLY=1 stops after the configure step, on a machine without a GPU too, and
# lists every path under /usr that the configuration names outside the bundle, LibTorch and the
# CUDA toolkit (on a machine with Debian's packages installed these would be found there and
# missing on the CUDA machine).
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

CONFIGURE_ONLY="${GPU_CHECK_CONFIGURE_ONLY:-0}"
archive="$BUNDLE/prefix.tar.xz"
[ -f "$archive" ] || { echo "error: $archive not found: run scripts/gpu_bundle.sh on a Debian 12 machine and bring $BUNDLE along" >&2; exit 1; }
UNPACKED="$BUILD_DIR/bundle"
stamp="$(stat -c '%s %Y' "$archive")"
if [ "$(cat "$UNPACKED/.from" 2> /dev/null)" != "$stamp" ]; then
  rm -rf "$UNPACKED"
  mkdir -p "$UNPACKED"
  tar -C "$UNPACKED" -xJf "$archive" || { echo "error: cannot unpack $archive" >&2; exit 1; }
  echo "$stamp" > "$UNPACKED/.from"
fi
# shellcheck source=/dev/null
source "$UNPACKED/prefix/env.sh"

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
print(os.path.dirname(torch.__file__), torch.__version__, torch.version.cuda or "none",
      int(torch._C._GLIBCXX_USE_CXX11_ABI), int(torch.cuda.is_available()), nccl or "-")
EOF
)
echo "[gpu_check] PyTorch $TORCH_VERSION, CUDA $TORCH_CUDA, cxx11 ABI $TORCH_ABI, GPU available $CUDA_OK"
[ "$TORCH_CUDA" != none ] || { echo "error: this PyTorch has no CUDA" >&2; exit 1; }
[ "$CUDA_OK" = 1 ] || [ "$CONFIGURE_ONLY" = 1 ] || { echo "error: PyTorch sees no GPU (torch.cuda.is_available() is False)" >&2; exit 1; }
if [ "$TORCH_ABI" != 1 ]; then
  echo "error: this PyTorch's LibTorch uses the pre-C++11 std::string ABI (_GLIBCXX_USE_CXX11_ABI=0);" \
    "the bundle's Debian libraries (OpenCV, yaml-cpp, spdlog, assimp) use the C++11 ABI and cannot" \
    "link with it. Use a PyTorch built with the C++11 ABI, or the cxx11-ABI LibTorch archive of" \
    "the same version (set TORCH_PREFIX_OVERRIDE to its root, the folder holding share/cmake/Torch)." >&2
  [ -n "${TORCH_PREFIX_OVERRIDE:-}" ] || exit 1
fi
# TORCH_PREFIX: the LibTorch root (share/cmake/Torch, lib, include), a wheel's torch/ folder.
TORCH_PREFIX="${TORCH_PREFIX_OVERRIDE:-$TORCH_PREFIX}"
# The wheel's CUDA runtime libraries (nvidia-* packages) are found next to torch by its RPATHs.
TORCH_LIB="$(cd "$TORCH_PREFIX/lib" 2> /dev/null && pwd || true)"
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
  -DSYMFM6D_TORCH_PREFIX="$TORCH_PREFIX" -DSYMFM6D_PYTHON="$(command -v "$PYTHON")" \
  -DCMAKE_PREFIX_PATH="$SYMFM6D_BUNDLE_PREFIX" \
  -DCMAKE_LIBRARY_ARCHITECTURE=x86_64-linux-gnu -DSYMFM6D_WITH_GLOO=OFF "${nccl_args[@]}" \
  > "$BUILD_DIR.configure.log" 2>&1 || { tail -40 "$BUILD_DIR.configure.log"; exit 1; }
if [ "$CONFIGURE_ONLY" = 1 ]; then
  echo "[gpu_check] configured in $((SECONDS - start)) s; package folders CMake chose:"
  grep -E '^[A-Za-z0-9_]+_DIR:PATH=' "$BUILD_DIR/CMakeCache.txt" | grep -v -- '-NOTFOUND' | sed 's/^/  /'
  # Paths under /usr that neither the bundle, LibTorch, the CUDA toolkit, the compiler nor the C
  # library provide.
  outside=$(grep -ohE '(^|[^A-Za-z0-9_./+-])/usr/[A-Za-z0-9_./+-]*' "$BUILD_DIR/CMakeCache.txt" \
    "$BUILD_DIR/build.ninja" | sed 's#^[^/]##' | grep -E '^/usr/(include|lib|share|local/lib)' | grep -vE '^/usr/local/cuda' |
    grep -vE '^/usr/lib/gcc/|^/usr/include/c\+\+/|^/usr/share/cmake-[0-9.]*(/|$)' |
    grep -vE '^/usr/lib/x86_64-linux-gnu/lib(c|m|dl|rt|pthread)\.(a|so)$' | sort -u || true)
  if [ -n "$outside" ]; then
    echo "error: the configuration names paths outside the bundle, LibTorch and CUDA:" >&2
    echo "$outside" | sed 's/^/  /' >&2
    exit 1
  fi
  echo "[gpu_check] the configuration names no /usr path outside the CUDA toolkit and the compiler's"
  exit 0
fi
# The binaries with *_CUDA tests (tensor, models, engine: trainer on CUDA with autocast and a
# checkpoint loaded on the CPU), and the benchmark.
TARGETS=(symfm6d_bench symfm6d_tensor_tests symfm6d_models_tests symfm6d_engine_tests)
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
# The benchmark's own flags decide what it times: forward passes (eval path, BN folded) of the
# paper configuration for 1 and 3 views and a training step, on cuda, with synchronisation;
# once in float32 and once under bfloat16 autocast (--amp).
BENCH_FLAGS=(--device cuda --skip-generation --paper-views 1,3)
bench_ok=1
for amp in "" --amp; do
  json="$BUILD_DIR/gpu_bench${amp:+_amp}.json"
  rm -f "$json"
  timeout "$(left)" "$BUILD_DIR/apps/symfm6d_bench" "${BENCH_FLAGS[@]}" $amp ${GPU_BENCH_FLAGS:-} \
    --json "$json" > "$BUILD_DIR.bench${amp:+_amp}.log" 2>&1 ||
    { tail -20 "$BUILD_DIR.bench${amp:+_amp}.log"; echo "error: symfm6d_bench --device cuda $amp failed" >&2; bench_ok=0; }
done

echo
echo "symfm6d GPU check, $(date -u +%Y-%m-%d), $(nvidia-smi --query-gpu=name --format=csv,noheader 2> /dev/null | head -1), PyTorch $TORCH_VERSION (CUDA $TORCH_CUDA)"
echo
echo "| what | float32 | bf16 autocast |"
echo "|---|---|---|"
echo "| build (configure + ${#TARGETS[@]} targets) | ${build_s} s | |"
echo "| ctest -R CUDA | $tests_ok: $tests_line | |"
"$PYTHON" - "$BUILD_DIR/gpu_bench.json" "$BUILD_DIR/gpu_bench_amp.json" << 'EOF'
import json, os, sys
def rows(path):
    if not os.path.exists(path):
        return {}
    out = {}
    for r in json.load(open(path))["results"]:
        name = r["name"]
        if "paper" in name and ("forward" in name or "train" in name):
            out[name.replace(", bf16 autocast", "")] = (
                f"{r['median_ms']:.1f} ms (p10 {r['p10_ms']:.1f}, p90 {r['p90_ms']:.1f}, {r['runs']} runs)")
    return out
plain, amp = rows(sys.argv[1]), rows(sys.argv[2])
for name in list(plain) + [n for n in amp if n not in plain]:
    print(f"| {name} | {plain.get(name, '-')} | {amp.get(name, '-')} |")
EOF
echo
echo "[gpu_check] done in $((SECONDS - start)) s; logs: $BUILD_DIR.{configure,build,ctest,bench,bench_amp}.log"
[ "$tests_ok" = passed ] && [ "$bench_ok" = 1 ]
