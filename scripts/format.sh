#!/usr/bin/env bash
# Formats the C++ sources with the project's .clang-format (clang-format 14, Debian 12).
#   bash scripts/format.sh           rewrite files in place
#   bash scripts/format.sh --check   list unformatted files and exit 1 if any
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
command -v clang-format >/dev/null || { echo "format.sh: clang-format is not installed (scripts/install_deps.sh)"; exit 2; }
version=$(clang-format --version | grep -oE '[0-9]+\.[0-9]+' | head -1)
case "$version" in 14.*) ;; *) echo "format.sh: warning: clang-format $version, the project uses 14" ;; esac
mapfile -t files < <(git ls-files -co --exclude-standard -- '*.h' '*.cc' '*.cpp' | grep -v '^third_party/' || true)
if [ "${1:-}" = "--check" ]; then
  bad=()
  for f in "${files[@]}"; do
    [ -f "$f" ] || continue
    if ! clang-format --style=file "$f" | cmp -s - "$f"; then bad+=("$f"); fi
  done
  if [ ${#bad[@]} -gt 0 ]; then
    printf 'not formatted (run bash scripts/format.sh):\n'; printf '  %s\n' "${bad[@]}"; exit 1
  fi
  echo "format.sh: ${#files[@]} files formatted"
else
  for f in "${files[@]}"; do [ -f "$f" ] && clang-format -i --style=file "$f"; done
  echo "format.sh: formatted ${#files[@]} files"
fi
