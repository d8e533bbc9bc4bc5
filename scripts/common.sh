# Shared by the scripts: paths, dependency install, configure and build. Source it.
set -euo pipefail
SYMFM6D_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
SYMFM6D_LIBTORCH="${SYMFM6D_LIBTORCH:-wheel}"  # scripts/install_deps.sh: wheel or debian
export SYMFM6D_LIBTORCH
if [ "$SYMFM6D_LIBTORCH" = debian ]; then
  BUILD_DIR="${BUILD_DIR:-$SYMFM6D_ROOT/build-torch1.13}"
else
  BUILD_DIR="${BUILD_DIR:-$SYMFM6D_ROOT/build}"
fi
BUILD_TYPE="${BUILD_TYPE:-Release}"
export CCACHE_SLOPPINESS="${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime}"
# Paths below the checkout are hashed relative to it, so that a second clone (CI's) reuses the
# compilations of the first.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$SYMFM6D_ROOT}"

# CMake arguments that select the LibTorch of scripts/install_deps.sh: the torch package in .venv
# and its Python (the tests use it), or nothing for Debian's LibTorch.
symfm6d_torch_cmake_args() {
  [ "$SYMFM6D_LIBTORCH" = debian ] && return 0
  local python="$SYMFM6D_ROOT/.venv/bin/python" prefix
  prefix="$("$python" -c 'import importlib.util as u
print(u.find_spec("torch").submodule_search_locations[0])')"
  echo "-DSYMFM6D_TORCH_PREFIX=$prefix -DSYMFM6D_PYTHON=$python"
}

symfm6d_install_and_build() {
  bash "$SYMFM6D_ROOT/scripts/install_deps.sh"
  local start=$SECONDS
  if [ ! -f "$BUILD_DIR/build.ninja" ]; then
    # shellcheck disable=SC2046,SC2086  # word splitting intended: lists of -D flags
    cmake -G Ninja -S "$SYMFM6D_ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE="$BUILD_TYPE" \
      $(symfm6d_torch_cmake_args) ${CMAKE_ARGS:-}
  fi
  # Two cores: two jobs. Torch translation units need about 1.5 GiB each.
  cmake --build "$BUILD_DIR" -j "${JOBS:-2}"
  echo "[build] done in $((SECONDS - start)) s ($BUILD_DIR)"
}
