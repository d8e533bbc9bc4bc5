#!/usr/bin/env bash
# The whole test suite: installs missing dependencies, builds, runs every test with ctest.
#   bash scripts/test.sh [extra ctest arguments]
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
symfm6d_install_and_build
cd "$BUILD_DIR"
ctest --output-on-failure -j "${JOBS:-2}" --timeout 600 "$@"
