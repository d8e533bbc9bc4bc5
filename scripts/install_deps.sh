#!/usr/bin/env bash
# Installs every build and run-time dependency of symfm6d from Debian 12's archive.
# Idempotent: packages already present are skipped; nothing is downloaded outside apt.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git clang-format
  libtorch-dev libopenblas0-pthread libopenblas-dev
  libeigen3-dev libopencv-dev libpcl-dev libnanoflann-dev
  libyaml-cpp-dev libspdlog-dev libfmt-dev libassimp-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libgloo-dev libbullet-dev libmatio-dev zlib1g-dev nlohmann-json3-dev libcli11-dev
  python3-torch
  glmark2-data libcgal-demo
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "[install_deps] all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "[install_deps] installing: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "[install_deps] done"
