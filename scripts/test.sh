#!/usr/bin/env bash
# The whole test suite: installs missing dependencies, builds, fetches the scanned meshes
# (scripts/fetch_scans.sh), runs every test with ctest, then
# the non-torch tests again under AddressSanitizer + UBSan (build-asan/).
#   bash scripts/test.sh [extra ctest arguments]
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
symfm6d_install_and_build
# The scanned meshes that the mesh tests load (data/scans/): a few seconds once, then a no-op.
bash "$SYMFM6D_ROOT/scripts/fetch_scans.sh"
cd "$BUILD_DIR"
ctest --output-on-failure -j "${JOBS:-2}" --timeout 600 "$@"
# The fast part of the sanitizer suite (scripts/sanitize.sh --ci); SYMFM6D_SKIP_SANITIZE=1 skips.
if [ "${SYMFM6D_SKIP_SANITIZE:-0}" != 1 ]; then
  bash "$SYMFM6D_ROOT/scripts/sanitize.sh" --ci
fi
