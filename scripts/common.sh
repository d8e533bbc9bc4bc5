# Shared by the scripts: paths, dependency install, configure and build. Source it.
set -euo pipefail
SYMFM6D_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${BUILD_DIR:-$SYMFM6D_ROOT/build}"
BUILD_TYPE="${BUILD_TYPE:-Release}"
export CCACHE_SLOPPINESS="${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime}"
# Paths below the checkout are hashed relative to it, so that a second clone (CI's) reuses the
# compilations of the first.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$SYMFM6D_ROOT}"

symfm6d_install_and_build() {
  bash "$SYMFM6D_ROOT/scripts/install_deps.sh"
  local start=$SECONDS
  if [ ! -f "$BUILD_DIR/build.ninja" ]; then
    cmake -G Ninja -S "$SYMFM6D_ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE="$BUILD_TYPE" ${CMAKE_ARGS:-}
  fi
  # Two cores: two jobs. Torch translation units need about 1.5 GiB each.
  cmake --build "$BUILD_DIR" -j "${JOBS:-2}"
  echo "[build] done in $((SECONDS - start)) s ($BUILD_DIR)"
}
