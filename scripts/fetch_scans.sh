#!/usr/bin/env bash
# Fetches the real scanned meshes used as non-symmetric objects, through the package managers only:
#   bash scripts/fetch_scans.sh [DIR]        (default DIR: data/scans, git-ignored)
# Writes, untextured and in the scans' own units (symfm6d scales and textures them when it loads
# them: symfm6d/mesh/scanned_objects.h, `symfm6d_objects prepare DIR --size-cm 12`):
#   DIR/bunny.obj             Stanford bunny, 69,666 faces   (Debian glmark2-data)
#   DIR/armadillo.off         Stanford armadillo, 52,000 f   (Debian libcgal-demo, data.tar.gz)
#   DIR/chinese_dragon.off    Chinese dragon, 19,994 f       (Debian libcgal-demo, data.tar.gz)
# Idempotent: a file already in DIR is kept; each file is written to a temporary and renamed.
# Every scan comes from a Debian package that scripts/install_deps.sh installs; no registry other
# than Debian's archive is needed. A missing package is an error naming it.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DIR="${1:-$ROOT/data/scans}"
CGAL_TARBALL=/usr/share/doc/libcgal-dev/data.tar.gz
BUNNY=/usr/share/glmark2/models/bunny.obj

fail() {
  echo "[fetch_scans] error: $*" >&2
  exit 1
}

need_package() {  # need_package PACKAGE FILE
  [ -f "$2" ] || fail "$2 is missing: install the Debian package '$1' (bash scripts/install_deps.sh)"
}

mkdir -p "$DIR"
WORK="$(mktemp -d "$DIR/.fetch.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT

# install_file SOURCE NAME: copy SOURCE to DIR/NAME through a temporary in DIR.
install_file() {
  [ -s "$1" ] || fail "$1 is empty or missing"
  cp "$1" "$DIR/.$2.tmp"
  mv -f "$DIR/.$2.tmp" "$DIR/$2"
  echo "[fetch_scans] $DIR/$2 ($(wc -c <"$DIR/$2") bytes)"
}

fetched=0
if [ ! -s "$DIR/bunny.obj" ]; then
  need_package glmark2-data "$BUNNY"
  install_file "$BUNNY" bunny.obj
  fetched=$((fetched + 1))
fi

if [ ! -s "$DIR/armadillo.off" ] || [ ! -s "$DIR/chinese_dragon.off" ]; then
  need_package libcgal-demo "$CGAL_TARBALL"
  tar -xzf "$CGAL_TARBALL" -C "$WORK" data/meshes/armadillo.off data/meshes/ChineseDragon-10kv.off ||
    fail "$CGAL_TARBALL does not hold data/meshes/armadillo.off and ChineseDragon-10kv.off"
  install_file "$WORK/data/meshes/armadillo.off" armadillo.off
  install_file "$WORK/data/meshes/ChineseDragon-10kv.off" chinese_dragon.off
  fetched=$((fetched + 2))
fi

echo "[fetch_scans] $DIR: 3 scans ($fetched fetched now)"
