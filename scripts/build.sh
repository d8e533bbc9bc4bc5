#!/usr/bin/env bash
# Installs missing dependencies, configures (ninja, Release, ccache if present) and builds.
#   BUILD_DIR=build BUILD_TYPE=Release CMAKE_ARGS="..." JOBS=2 bash scripts/build.sh
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
symfm6d_install_and_build
