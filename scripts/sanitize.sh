#!/usr/bin/env bash
# Builds the `asan` preset (build-asan/, RelWithDebInfo, -fsanitize=address,undefined with UB
# fatal) and runs the tests under AddressSanitizer and UndefinedBehaviorSanitizer.
#   bash scripts/sanitize.sh           every test (the torch layers too: slow, large build)
#   bash scripts/sanitize.sh --fast    only the non-torch test binaries (core, geometry, eval,
#                                      preprocess, io, mesh, render)
#   bash scripts/sanitize.sh --ci      the part scripts/test.sh (and so CI) runs: core, geometry,
#                                      eval, preprocess, io (mesh and render add ~3 min of
#                                      tests under ASan on 2 cores, kept out of CI)
#   JOBS=1 bash scripts/sanitize.sh --fast -R BopScene    extra arguments go to ctest
# Any sanitizer report stops the test binary (halt_on_error) and fails its test. Leak detection
# is on: Debian's LibTorch (ATen, nn modules, autograd, Adam, the intra-op pool) reports no leaks
# at exit. Set ASAN_OPTIONS yourself (e.g. ...:detect_leaks=0) to override the defaults.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
BUILD_DIR="$SYMFM6D_ROOT/build-asan"
FAST_TARGETS=(symfm6d_core_tests symfm6d_geometry_tests symfm6d_eval_tests
              symfm6d_preprocess_tests symfm6d_io_tests symfm6d_mesh_tests symfm6d_render_tests)
CI_TARGETS=(symfm6d_core_tests symfm6d_geometry_tests symfm6d_eval_tests
            symfm6d_preprocess_tests symfm6d_io_tests)
fast=0
if [ "${1:-}" = "--fast" ]; then fast=1; shift; fi
if [ "${1:-}" = "--ci" ]; then fast=1; FAST_TARGETS=("${CI_TARGETS[@]}"); shift; fi

bash "$SYMFM6D_ROOT/scripts/install_deps.sh"
cd "$SYMFM6D_ROOT"
# shellcheck disable=SC2046  # word splitting intended: a list of -D flags
if [ ! -f "$BUILD_DIR/build.ninja" ]; then cmake --preset asan $(symfm6d_torch_cmake_args); fi
export ASAN_OPTIONS="${ASAN_OPTIONS:-halt_on_error=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
start=$SECONDS
if [ "$fast" = 1 ]; then
  cmake --build "$BUILD_DIR" -j "${JOBS:-2}" --target "${FAST_TARGETS[@]}"
  labels="^($(IFS='|'; echo "${FAST_TARGETS[*]}"))\$"
  ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${JOBS:-2}" --timeout 900 -L "$labels" "$@"
else
  cmake --build "$BUILD_DIR" -j "${JOBS:-2}"
  ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${JOBS:-2}" --timeout 1800 "$@"
fi
echo "[sanitize] no sanitizer reports, all selected tests pass ($((SECONDS - start)) s, $BUILD_DIR)"
