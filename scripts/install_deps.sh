#!/usr/bin/env bash
# Installs every build and run-time dependency of symfm6d: Debian 12 packages with apt, and
# LibTorch as the pinned PyTorch wheel from PyPI in a project-local virtual environment (.venv,
# git-ignored), which CMake takes LibTorch from (scripts/common.sh).
#   SYMFM6D_LIBTORCH=wheel   (default) PyTorch $TORCH_VERSION (below) from PyPI into .venv
#   SYMFM6D_LIBTORCH=debian  the fallback: Debian's libtorch-dev 1.13.1 (CPU only)
# Pin: torch 2.11.0, whose PyPI build for Linux x86_64 is the CUDA 13.0 one (2.11.0+cu130): the
# same CUDA as the toolkit on the project's machines (nvcc 13.0), so that one LibTorch builds the
# CPU and the CUDA paths. It runs on machines without a GPU (torch::cuda::is_available() false).
# Idempotent: packages and a .venv with the pinned torch already present are skipped.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
LIBTORCH="${SYMFM6D_LIBTORCH:-wheel}"
TORCH_VERSION="2.11.0"
NUMPY_VERSION="2.4.6"  # torch's tensor/NumPy bridge: the Python scripts' fixtures use it

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git clang-format
  libopenblas0-pthread libopenblas-dev
  libeigen3-dev libopencv-dev libpcl-dev libnanoflann-dev
  libyaml-cpp-dev libspdlog-dev libfmt-dev libassimp-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libgloo-dev libbullet-dev libmatio-dev zlib1g-dev nlohmann-json3-dev libcli11-dev
  python3 python3-venv
  glmark2-data libcgal-demo
)
case "$LIBTORCH" in
  wheel) ;;
  debian) PACKAGES+=(libtorch-dev python3-torch) ;;
  *) echo "[install_deps] SYMFM6D_LIBTORCH=$LIBTORCH: use 'wheel' or 'debian'" >&2; exit 2 ;;
esac

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "[install_deps] all ${#PACKAGES[@]} packages present"
else
  echo "[install_deps] installing: ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
  echo "[install_deps] packages done"
fi

if [ "$LIBTORCH" = wheel ]; then
  VENV="$ROOT/.venv"
  venv_torch() {  # the torch version in .venv, empty when there is none
    "$VENV/bin/python" -c 'import importlib.metadata as m; print(m.version("torch"))' \
      2>/dev/null || true
  }
  have="$(venv_torch)"
  if [ "${have%%+*}" != "$TORCH_VERSION" ]; then
    echo "[install_deps] torch $TORCH_VERSION from PyPI into $VENV (about 4.6 GB with its CUDA" \
         "libraries; a few minutes)"
    [ -x "$VENV/bin/python" ] || /usr/bin/python3 -m venv "$VENV"
    "$VENV/bin/pip" install --disable-pip-version-check -q "torch==$TORCH_VERSION" \
      "numpy==$NUMPY_VERSION"
  fi
  echo "[install_deps] LibTorch: torch $(venv_torch) in $VENV"
fi
echo "[install_deps] done"
