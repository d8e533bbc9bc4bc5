#!/usr/bin/env bash
# Prepares, on this Debian 12 machine, everything a CUDA machine without a package manager needs
# to build symfm6d besides PyTorch (its LibTorch), the CUDA toolkit, CMake, Ninja/Make and a
# C++17 compiler: the Debian packages' files, unpacked, pruned to what the build reads and the
# programs load, and packed into one archive that travels with the working tree.
#
#   bash scripts/gpu_bundle.sh [BUNDLE_DIR]        (default: gpu_bundle/, git-ignored)
#   then, on the CUDA machine:  bash scripts/gpu_check.sh [BUNDLE_DIR]
#
# BUNDLE_DIR then holds prefix.tar.xz (the files and prefix/env.sh, 56 MiB: the working tree and
# the bundle must stay under 64 MiB together) and packages.txt; the .deb files are kept in
# SYMFM6D_BUNDLE_DEBS (default .cache/gpu_bundle_debs, git-ignored), outside the bundle.
# What it brings (apt-get download + dpkg -x into a scratch prefix, nothing into /):
#  - headers, CMake configs, pkg-config files and .so links ("-dev" packages) of what
#    third_party/dependencies.cmake and the layers' CMakeLists find: Eigen, OpenCV (the -dev
#    package of every module: its CMake config names them all), nanoflann, yaml-cpp, spdlog, fmt,
#    assimp (and draco, minizip, which its config names), matio, zlib, nlohmann-json, CLI11,
#    GoogleTest, Bullet, Gloo headers, pkgconf (pkg-config finds matio and Bullet);
#  - the run-time libraries of those: the packages owning every library in the `ldd` closure of
#    the libraries symfm6d links (OpenCV core/imgproc/imgcodecs/features2d, assimp, yaml-cpp,
#    spdlog, fmt, matio, Bullet, ...);
#  - not: glibc, libgcc, libstdc++ (the CUDA machine's compiler brings them; the bundle's
#    libraries need glibc >= 2.36 and GLIBCXX_3.4.30, i.e. Debian 12 / Ubuntu 22.04 or newer),
#    and not LibTorch or its dependencies (PyTorch brings its own).
# Pruned away: static libraries (but GoogleTest's and draco's, which their configs name),
# documentation, manual pages and translations, every shared library outside that closure, and
# the OpenCV modules symfm6d does not load (their entries leave OpenCV's CMake config). Then the
# CMake and pkg-config files are made relocatable (absolute /usr paths rewritten), every library
# a kept library needs is checked to be in the bundle or in glibc/libstdc++/libgcc, and
# prefix/env.sh sets CMAKE_PREFIX_PATH, PKG_CONFIG_PATH, LD_LIBRARY_PATH and PATH for wherever the
# archive is unpacked (gpu_check.sh: BUILD_DIR/bundle). packages.txt lists every package and version.
#   SYMFM6D_BUNDLE_CHECK=1 bash scripts/gpu_bundle.sh   also checks, against the build in
#   BUILD_DIR (default build/), that every header it read under /usr comes from a package in
#   the bundle or from the compiler and C library, and runs gpu_check.sh's configure step
#   (GPU_CHECK_CONFIGURE_ONLY=1) with the .venv's PyTorch, which fails on any /usr path the
#   configuration names outside the CUDA toolkit, the compiler and the C library.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUNDLE="$(mkdir -p "${1:-$ROOT/gpu_bundle}" && cd "${1:-$ROOT/gpu_bundle}" && pwd)"
DEBS="$(mkdir -p "${SYMFM6D_BUNDLE_DEBS:-$ROOT/.cache/gpu_bundle_debs}" &&
  cd "${SYMFM6D_BUNDLE_DEBS:-$ROOT/.cache/gpu_bundle_debs}" && pwd)"
SCRATCH="$(mktemp -d /tmp/symfm6d_bundle.XXXXXX)"
trap 'rm -rf "$SCRATCH"' EXIT
PREFIX="$SCRATCH/prefix"
ARCH_LIB=usr/lib/x86_64-linux-gnu
command -v apt-get > /dev/null && command -v dpkg > /dev/null ||
  { echo "error: run this on a Debian/Ubuntu machine with apt (it downloads .deb files)" >&2; exit 1; }

OPENCV_MODULES=(calib3d contrib core dnn features2d flann highgui imgcodecs imgproc ml objdetect
  photo shape stitching superres video videoio videostab viz)
DEV_PACKAGES=(libeigen3-dev libopencv-dev libnanoflann-dev libyaml-cpp-dev libspdlog-dev libfmt-dev
  libassimp-dev libdraco-dev libminizip-dev libmatio-dev zlib1g-dev nlohmann-json3-dev
  libcli11-dev libgtest-dev libgmock-dev libgloo-dev libbullet-dev pkgconf pkgconf-bin libpkgconf3)
for m in "${OPENCV_MODULES[@]}"; do DEV_PACKAGES+=("libopencv-$m-dev" "libopencv-${m}406"); done
# Libraries symfm6d links; their ldd closure (and pkgconf's) gives the run-time packages and the
# libraries kept.
LINKED=(libopencv_core.so libopencv_imgproc.so libopencv_imgcodecs.so libopencv_features2d.so
  libassimp.so libyaml-cpp.so libspdlog.so libfmt.so libmatio.so libz.so
  libminizip.so libdraco.so libBulletSoftBody.so libBulletDynamics.so libBulletCollision.so
  libLinearMath.so)
# The CUDA machine's own C/C++ runtime; LibTorch's come with PyTorch.
EXCLUDE='^(libc6|libc6-dev|libgcc-s1|libstdc\+\+6|libcrypt1|libtorch.*|libc10.*)$'
# Static libraries that CMake configs name (GoogleTest is static on Debian; draco's config checks
# its archive exists).
KEEP_STATIC='^lib(gtest|gtest_main|gmock|gmock_main|draco)\.a$'

for p in "${DEV_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2> /dev/null | grep -q "install ok installed" ||
    { echo "error: $p is not installed here (bash scripts/install_deps.sh first)" >&2; exit 1; }
done

# The ldd closure of LINKED: every library file (real path), the name the loader asks for
# (SONAME) and where it found it, then their packages in one dpkg -S call (usrmerge: a path
# under /lib is owned as /lib/... or /usr/lib/...).
declare -A FILES=() KEEP=() SONAME_OF=()
ELVES=(/usr/bin/pkgconf)  # programs the bundle runs
for lib in "${LINKED[@]}"; do ELVES+=("/$ARCH_LIB/$lib"); done
for elf in "${ELVES[@]}"; do
  real=$(readlink -f "$elf")
  [ -f "$real" ] || { echo "error: $elf not found" >&2; exit 1; }
  FILES[$real]=1
  KEEP[$(basename "$real")]=1
  while read -r soname path; do
    dep=$(readlink -f "$path")
    FILES[$dep]=1
    FILES[${dep#/usr}]=1
    KEEP[$(basename "$dep")]=1
    SONAME_OF[$soname]=$dep
  done < <(ldd "$real" | awk '$2 == "=>" && $3 ~ /^\// {print $1, $3}')
done
declare -A RUNTIME=()
while IFS= read -r p; do RUNTIME[$p]=1; done < <(dpkg -S "${!FILES[@]}" 2> /dev/null |
  cut -d: -f1 | tr ',' '\n' | sed 's/^ *//' | sort -u)
ALL=()
for p in "${DEV_PACKAGES[@]}" "${!RUNTIME[@]}"; do
  [[ "$p" =~ $EXCLUDE ]] || ALL+=("$p")
done
mapfile -t ALL < <(printf '%s\n' "${ALL[@]}" | sort -u)

mkdir -p "$PREFIX"
: > "$BUNDLE/packages.txt"
(
  cd "$DEBS"
  for p in "${ALL[@]}"; do
    v=$(dpkg-query -W -f='${Version}' "$p")
    a=$(dpkg-query -W -f='${Architecture}' "$p")
    # The installed version, else the archive's (a binary rebuild such as 1.47.0-2+b2).
    if ! ls "${p}_"*"_$a.deb" > /dev/null 2>&1; then
      apt-get download -qq "$p=$v" 2> /dev/null || apt-get download -qq "$p" 2> /dev/null ||
        { echo "error: apt-get download $p failed" >&2; exit 1; }
    fi
    deb=$(ls "${p}_"*"_$a.deb" | head -1)
    echo "$p $(basename "$deb")" >> "$BUNDLE/packages.txt"
    dpkg -x "$deb" "$PREFIX"
  done
)
unpacked=$(du -sm "$PREFIX" | cut -f1)

# Prune: documentation, static libraries but those configs name, shared libraries outside the
# closure (and links left dangling by that), and the OpenCV modules outside it.
rm -rf "$PREFIX"/usr/share/{doc,man,locale,lintian,info,bug,bash-completion}
while IFS= read -r -d '' f; do
  [[ "$(basename "$f")" =~ $KEEP_STATIC ]] || rm -f "$f"
done < <(find "$PREFIX" -name '*.a' -print0)
while IFS= read -r -d '' f; do
  [ -n "${KEEP[$(basename "$f")]:-}" ] || rm -f "$f"
done < <(find "$PREFIX" -type f -name 'lib*.so*' -print0)
cv_modules="$PREFIX/$ARCH_LIB/cmake/opencv4/OpenCVModules-release.cmake"
[ -f "$cv_modules" ] || { echo "error: $cv_modules not in libopencv-dev" >&2; exit 1; }
for m in $(sed -n 's/^list(APPEND _cmake_import_check_targets \(opencv_[a-z0-9_]*\) )$/\1/p' "$cv_modules"); do
  [ -e "$PREFIX/$ARCH_LIB/lib$m.so" ] ||
    sed -i -e "/^list(APPEND _cmake_import_check_targets $m )\$/d" \
      -e "/^list(APPEND _cmake_import_check_files_for_$m /d" "$cv_modules"
done
# Names the loader asks for that Debian resolves through update-alternatives (BLAS, LAPACK):
# a link in the library folder, since dpkg -x makes no alternatives.
for soname in "${!SONAME_OF[@]}"; do
  real="${SONAME_OF[$soname]}"
  [[ "$real" == /usr/* ]] || real="/usr$real"
  if [ -f "$PREFIX$real" ] && [ ! -e "$PREFIX/$ARCH_LIB/$soname" ] &&
    [ ! -e "$PREFIX/lib/x86_64-linux-gnu/$soname" ]; then
    ln -s "$(realpath --relative-to="$PREFIX/$ARCH_LIB" "$PREFIX$real")" "$PREFIX/$ARCH_LIB/$soname"
  fi
done
# Absolute links (zlib1g-dev's libz.so -> /lib/...) point into the prefix, relative.
while IFS= read -r -d '' l; do
  t=$(readlink "$l")
  [[ "$t" == /* ]] || continue
  for c in "$PREFIX$t" "$PREFIX/usr$t" "$PREFIX${t#/usr}"; do
    if [ -e "$c" ]; then ln -sfn "$(realpath --relative-to="$(dirname "$l")" "$c")" "$l"; break; fi
  done
  [[ "$(readlink "$l")" != /* ]] || rm -f "$l"
done < <(find "$PREFIX" -type l -print0)
find "$PREFIX" -xtype l -delete

# Relocatable: CMake export files that hard-code /usr (library paths, or draco's
# set(_IMPORT_PREFIX "/usr")), pkg-config files with prefix=/usr.
while IFS= read -r -d '' f; do
  if grep -q '^set(_IMPORT_PREFIX "/usr")$' "$f"; then
    up=$(realpath --relative-to="$(dirname "$f")" "$PREFIX/usr")
    sed -i "s#^set(_IMPORT_PREFIX \"/usr\")\$#get_filename_component(_IMPORT_PREFIX \"\${CMAKE_CURRENT_LIST_DIR}/$up\" ABSOLUTE)#" "$f"
  fi
  sed -i -e 's#/usr/lib/x86_64-linux-gnu/librt\.a#rt#g' \
    -e 's#"/usr/lib/x86_64-linux-gnu/lib\([a-z0-9_+-]*\)\.\(so[.0-9]*\|a\)"#"${_IMPORT_PREFIX}/lib/x86_64-linux-gnu/lib\1.\2"#g' \
    -e 's#\([;>:]\)/usr/lib/x86_64-linux-gnu/lib\([a-z0-9_+-]*\)\.so\([;>"]\)#\1${_IMPORT_PREFIX}/lib/x86_64-linux-gnu/lib\2.so\3#g' \
    "$f"
done < <(find "$PREFIX" -name '*.cmake' -print0)
while IFS= read -r -d '' f; do
  sed -i -e 's#^prefix=/usr$#prefix=${pcfiledir}/../../..#' \
    -e 's#-L/usr/lib/x86_64-linux-gnu/hdf5/serial/lib -lhdf5##' \
    -e 's#-I/usr/lib/x86_64-linux-gnu/hdf5/serial/include##' "$f"
  case "$f" in */usr/share/pkgconfig/*) sed -i 's#^prefix=${pcfiledir}/../../..$#prefix=${pcfiledir}/../..#' "$f" ;; esac
done < <(find "$PREFIX" -name '*.pc' -print0)
left=$(grep -rlE '[";:>]/usr/lib/x86_64-linux-gnu/[^";>]*\.(so[.0-9]*|a)[";>]|^set\(_IMPORT_PREFIX "/usr"\)' \
  --include='*.cmake' "$PREFIX" || true)
[ -z "$left" ] || { echo "error: CMake files still name libraries under /usr:" >&2; echo "$left" >&2; exit 1; }

# Every library a kept library needs is in the bundle or in the C/C++ runtime left out.
declare -A HAVE=()
while IFS= read -r f; do HAVE[$(basename "$f")]=1; done < <(find "$PREFIX" \( -type f -o -type l \) -name '*.so*')
for p in libc6 libgcc-s1 libstdc++6 libcrypt1; do
  while IFS= read -r f; do HAVE[$(basename "$f")]=1; done < <(dpkg -L "$p" | grep '\.so')
done
missing=$(find "$PREFIX" -type f -name 'lib*.so*' -exec readelf -d {} + 2> /dev/null |
  sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | sort -u | while read -r n; do
    [ -n "${HAVE[$n]:-}" ] || echo "$n"
  done)
[ -z "$missing" ] || { echo "error: libraries needed but not in the bundle: $missing" >&2; exit 1; }

cat > "$PREFIX/env.sh" << 'EOF'
# Source this: the unpacked Debian packages of scripts/gpu_bundle.sh, wherever they lie now.
_symfm6d_bundle="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
export SYMFM6D_BUNDLE_PREFIX="$_symfm6d_bundle/usr"
export CMAKE_PREFIX_PATH="$_symfm6d_bundle/usr${CMAKE_PREFIX_PATH:+;$CMAKE_PREFIX_PATH}"
export PKG_CONFIG_PATH="$_symfm6d_bundle/usr/lib/x86_64-linux-gnu/pkgconfig:$_symfm6d_bundle/usr/share/pkgconfig${PKG_CONFIG_PATH:+:$PKG_CONFIG_PATH}"
export LD_LIBRARY_PATH="$_symfm6d_bundle/usr/lib/x86_64-linux-gnu:$_symfm6d_bundle/lib/x86_64-linux-gnu${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export PATH="$PATH:$_symfm6d_bundle/usr/bin"
# pkgconf from the bundle only when the machine has no pkg-config of its own.
command -v pkg-config > /dev/null || export PKG_CONFIG="$_symfm6d_bundle/usr/bin/pkgconf"
unset _symfm6d_bundle
EOF
rm -f "$BUNDLE/env.sh"
rm -rf "$BUNDLE/prefix"  # an unpacked prefix from an earlier version of this script
pruned=$(du -sm "$PREFIX" | cut -f1)
tar -C "$SCRATCH" -cf - prefix | xz -T2 -9 > "$BUNDLE/prefix.tar.xz.part"
mv "$BUNDLE/prefix.tar.xz.part" "$BUNDLE/prefix.tar.xz"
echo "[gpu_bundle] ${#ALL[@]} packages ($(du -sh "$DEBS" | cut -f1) of .deb files in $DEBS):" \
  "${unpacked} MiB unpacked, ${pruned} MiB after pruning," \
  "$(du -m "$BUNDLE/prefix.tar.xz" | cut -f1) MiB in $BUNDLE/prefix.tar.xz;" \
  "whole bundle $(du -sm "$BUNDLE" | cut -f1) MiB"

if [ "${SYMFM6D_BUNDLE_CHECK:-0}" = 1 ]; then
  build="${BUILD_DIR:-$ROOT/build}"
  [ -f "$build/.ninja_deps" ] || { echo "error: $build has no ninja build to check against (bash scripts/build.sh)" >&2; exit 1; }
  # Headers the build read under /usr, by package: each must be in the bundle, or belong to the
  # compiler and C library (the CUDA machine's own), or to LibTorch / CUDA.
  declare -A BUNDLED=() TOOLCHAIN=([libc6-dev]=1 [linux-libc-dev]=1 [libstdc++-12-dev]=1 [libgcc-12-dev]=1)
  for p in "${ALL[@]}"; do BUNDLED[$p]=1; done
  bad=$( (cd "$build" && ninja -t deps) | sed -n 's#^ *\(/usr/[^ ]*\)$#\1#p' | sort -u |
    grep -vE '^/usr/local/cuda' | xargs -r realpath -e | sort -u | xargs -r dpkg -S 2> /dev/null |
    cut -d: -f1 | tr ',' '\n' | sed 's/^ *//' | sort -u | while read -r p; do
      [ -n "${BUNDLED[$p]:-}" ] || [ -n "${TOOLCHAIN[$p]:-}" ] || echo "$p"
    done)
  [ -z "$bad" ] || { echo "error: $build read headers of packages the bundle lacks: $bad" >&2; exit 1; }
  echo "[gpu_bundle] every header $build read under /usr is in the bundle or the toolchain's"
  python="$ROOT/.venv/bin/python"
  [ -x "$python" ] || { echo "error: $python not found (bash scripts/install_deps.sh)" >&2; exit 1; }
  GPU_CHECK_CONFIGURE_ONLY=1 PYTHON="$python" BUILD_DIR="$SCRATCH/build-gpu" \
    bash "$ROOT/scripts/gpu_check.sh" "$BUNDLE"
fi
