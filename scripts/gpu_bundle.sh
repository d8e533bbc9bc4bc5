#!/usr/bin/env bash
# Prepares, on this Debian 12 machine, everything a CUDA machine without a package manager needs
# to build symfm6d besides PyTorch (its LibTorch), CMake, Ninja/Make and a C++17 compiler:
# the Debian packages' files unpacked into a prefix inside the working tree, carried with it.
#
#   bash scripts/gpu_bundle.sh [BUNDLE_DIR]        (default: gpu_bundle/, git-ignored)
#   then, on the CUDA machine:  bash scripts/gpu_check.sh [BUNDLE_DIR]
#
# What it brings (apt-get download + dpkg -x into BUNDLE_DIR/prefix, nothing into /):
#  - headers, CMake configs, pkg-config files and .so links ("-dev" packages) of what
#    third_party/dependencies.cmake finds: Eigen, OpenCV (every module's -dev package: its CMake
#    config checks that every module's library exists), nanoflann, yaml-cpp, spdlog, fmt,
#    assimp (and draco, minizip, which its config names), matio, zlib, nlohmann-json, CLI11,
#    GoogleTest, Gloo (c10d's Gloo header includes it), pkgconf (pkg-config finds matio);
#  - the run-time libraries of those: every Debian package that owns a library that `ldd` lists
#    for the libraries symfm6d links (OpenCV core/imgproc/imgcodecs/features2d, assimp, yaml-cpp,
#    spdlog, fmt, matio, gtest), transitively, and each OpenCV module's own library package;
#  - not: glibc, libgcc, libstdc++ (the CUDA machine's compiler brings them; the bundle's
#    libraries need glibc >= 2.36 and GLIBCXX_3.4.30, i.e. Debian 12 / Ubuntu 22.04 or newer),
#    and not LibTorch or its dependencies (PyTorch brings its own).
# Afterwards the CMake and pkg-config files are made relocatable (absolute /usr paths rewritten)
# and BUNDLE_DIR/env.sh sets CMAKE_PREFIX_PATH, PKG_CONFIG_PATH, LD_LIBRARY_PATH and PATH from
# wherever the bundle lies. BUNDLE_DIR/packages.txt lists every package and version.
#   SYMFM6D_BUNDLE_CHECK=1 bash scripts/gpu_bundle.sh   also configures symfm6d (configure only,
#   in a scratch folder) against the bundle and Debian's LibTorch, and lists what still resolved
#   outside the bundle.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUNDLE="$(mkdir -p "${1:-$ROOT/gpu_bundle}" && cd "${1:-$ROOT/gpu_bundle}" && pwd)"
PREFIX="$BUNDLE/prefix"
ARCH_LIB=usr/lib/x86_64-linux-gnu
command -v apt-get > /dev/null && command -v dpkg > /dev/null ||
  { echo "error: run this on a Debian/Ubuntu machine with apt (it downloads .deb files)" >&2; exit 1; }

OPENCV_MODULES=(calib3d contrib core dnn features2d flann highgui imgcodecs imgproc ml objdetect
  photo shape stitching superres video videoio videostab viz)
DEV_PACKAGES=(libeigen3-dev libopencv-dev libnanoflann-dev libyaml-cpp-dev libspdlog-dev libfmt-dev
  libassimp-dev libdraco-dev libminizip-dev libmatio-dev zlib1g-dev nlohmann-json3-dev
  libcli11-dev libgtest-dev libgmock-dev libgloo-dev pkgconf pkgconf-bin libpkgconf3)
for m in "${OPENCV_MODULES[@]}"; do DEV_PACKAGES+=("libopencv-$m-dev" "libopencv-${m}406"); done
# Libraries symfm6d links; their ldd closure gives the run-time packages.
LINKED=(libopencv_core.so libopencv_imgproc.so libopencv_imgcodecs.so libopencv_features2d.so
  libassimp.so libyaml-cpp.so libspdlog.so libfmt.so libmatio.so libz.so
  libminizip.so libdraco.so)
# The CUDA machine's own C/C++ runtime; LibTorch's come with PyTorch.
EXCLUDE='^(libc6|libc6-dev|libgcc-s1|libstdc\+\+6|libcrypt1|libtorch.*|libc10.*)$'

for p in "${DEV_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2> /dev/null | grep -q "install ok installed" ||
    { echo "error: $p is not installed here (bash scripts/install_deps.sh first)" >&2; exit 1; }
done

# Every library file in the ldd closure of LINKED, then their packages in one dpkg -S call
# (usrmerge: a path under /lib is owned as /lib/... or /usr/lib/...).
declare -A FILES=()
for lib in "${LINKED[@]}"; do
  real=$(readlink -f "/$ARCH_LIB/$lib")
  [ -f "$real" ] || { echo "error: /$ARCH_LIB/$lib not found" >&2; exit 1; }
  FILES[$real]=1
  for dep in $(ldd "$real" | awk '/=> \//{print $3}'); do
    dep=$(readlink -f "$dep")
    FILES[$dep]=1
    FILES[${dep#/usr}]=1
  done
done
declare -A RUNTIME=()
while IFS= read -r p; do RUNTIME[$p]=1; done < <(dpkg -S "${!FILES[@]}" 2> /dev/null |
  cut -d: -f1 | tr ',' '\n' | sed 's/^ *//' | sort -u)
ALL=()
for p in "${DEV_PACKAGES[@]}" "${!RUNTIME[@]}"; do
  [[ "$p" =~ $EXCLUDE ]] || ALL+=("$p")
done
mapfile -t ALL < <(printf '%s\n' "${ALL[@]}" | sort -u)

mkdir -p "$BUNDLE/debs"
rm -rf "$PREFIX"
mkdir -p "$PREFIX"
: > "$BUNDLE/packages.txt"
(
  cd "$BUNDLE/debs"
  for p in "${ALL[@]}"; do
    v=$(dpkg-query -W -f='${Version}' "$p")
    a=$(dpkg-query -W -f='${Architecture}' "$p")
    # The installed version, else the archive's (a binary rebuild such as 1.47.0-2+b2).
    if ! ls "${p}_"*"_$a.deb" > /dev/null 2>&1; then
      apt-get download -qq "$p=$v" 2> /dev/null || apt-get download -qq "$p" 2> /dev/null ||
        { echo "error: apt-get download $p failed" >&2; exit 1; }
    fi
    echo "$p $(basename "$(ls "${p}_"*"_$a.deb" | head -1)")" >> "$BUNDLE/packages.txt"
  done
)
for deb in "$BUNDLE"/debs/*.deb; do dpkg -x "$deb" "$PREFIX"; done

# Relocatable: CMake export files that hard-code /usr, pkg-config files with prefix=/usr.
while IFS= read -r -d '' f; do
  sed -i -e 's#/usr/lib/x86_64-linux-gnu/librt\.a#rt#g' \
    -e 's#"/usr/lib/x86_64-linux-gnu/lib\([a-z0-9_+-]*\)\.so"#"${_IMPORT_PREFIX}/lib/x86_64-linux-gnu/lib\1.so"#g' \
    -e 's#\([;>]\)/usr/lib/x86_64-linux-gnu/lib\([a-z0-9_+-]*\)\.so\([;>"]\)#\1${_IMPORT_PREFIX}/lib/x86_64-linux-gnu/lib\2.so\3#g' \
    "$f"
done < <(find "$PREFIX" -name '*.cmake' -print0)
while IFS= read -r -d '' f; do
  sed -i -e 's#^prefix=/usr$#prefix=${pcfiledir}/../../..#' \
    -e 's#-L/usr/lib/x86_64-linux-gnu/hdf5/serial/lib -lhdf5##' \
    -e 's#-I/usr/lib/x86_64-linux-gnu/hdf5/serial/include##' "$f"
  case "$f" in */usr/share/pkgconfig/*) sed -i 's#^prefix=${pcfiledir}/../../..$#prefix=${pcfiledir}/../..#' "$f" ;; esac
done < <(find "$PREFIX" -name '*.pc' -print0)

cat > "$BUNDLE/env.sh" << 'EOF'
# Source this: the unpacked Debian packages of scripts/gpu_bundle.sh, wherever they lie now.
_symfm6d_bundle="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/prefix"
export SYMFM6D_BUNDLE_PREFIX="$_symfm6d_bundle/usr"
export CMAKE_PREFIX_PATH="$_symfm6d_bundle/usr${CMAKE_PREFIX_PATH:+;$CMAKE_PREFIX_PATH}"
export PKG_CONFIG_PATH="$_symfm6d_bundle/usr/lib/x86_64-linux-gnu/pkgconfig:$_symfm6d_bundle/usr/share/pkgconfig${PKG_CONFIG_PATH:+:$PKG_CONFIG_PATH}"
export LD_LIBRARY_PATH="$_symfm6d_bundle/usr/lib/x86_64-linux-gnu:$_symfm6d_bundle/lib/x86_64-linux-gnu${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export PATH="$PATH:$_symfm6d_bundle/usr/bin"
# pkgconf from the bundle only when the machine has no pkg-config of its own.
command -v pkg-config > /dev/null || export PKG_CONFIG="$_symfm6d_bundle/usr/bin/pkgconf"
unset _symfm6d_bundle
EOF
echo "[gpu_bundle] ${#ALL[@]} packages, $(du -sh "$PREFIX" | cut -f1) unpacked in $PREFIX" \
  "($(du -sh "$BUNDLE/debs" | cut -f1) of .deb files in $BUNDLE/debs, not needed on the GPU machine)"

if [ "${SYMFM6D_BUNDLE_CHECK:-0}" = 1 ]; then
  scratch=$(mktemp -d /tmp/symfm6d_bundle_check.XXXXXX)
  (
    source "$BUNDLE/env.sh"
    cmake -G Ninja -S "$ROOT" -B "$scratch" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_LIBRARY_ARCHITECTURE=x86_64-linux-gnu > "$scratch/configure.log" 2>&1 ||
      { tail -30 "$scratch/configure.log"; exit 1; }
  )
  echo "[gpu_bundle] configure check in $scratch: OK. Package folders CMake chose:"
  grep -E '^[A-Za-z0-9_]+_DIR:PATH=' "$scratch/CMakeCache.txt" | grep -v -- '-NOTFOUND' | sed 's/^/  /'
  outside=$(grep -oE '/usr/(include|lib/x86_64-linux-gnu|share)/[^ ;"]*' "$scratch/build.ninja" |
    grep -vE '/usr/include/(torch|ATen|c10|caffe2)|libtorch|libc10|/usr/lib/x86_64-linux-gnu/cmake/(Torch|Caffe2)' |
    sort -u || true)
  if [ -n "$outside" ]; then
    echo "[gpu_bundle] paths outside the bundle in build.ninja (besides LibTorch's):"
    echo "$outside" | sed 's/^/  /'
  else
    echo "[gpu_bundle] build.ninja names no /usr path besides LibTorch's"
  fi
fi
