#!/usr/bin/env bash
# Formats the C++ sources with the repository's .clang-format (Debian's
# clang-format; installed on first use like every other tool here).
#   scripts/format.sh           rewrite every .cpp/.hpp in place (tracked, or new and not ignored)
#   scripts/format.sh --check   list the files that differ; exit 1 if any
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
if ! command -v clang-format >/dev/null 2>&1; then
  sudo=""; [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get install -y --no-install-recommends clang-format >/dev/null 2>&1 || true
fi
if ! command -v clang-format >/dev/null 2>&1; then
  echo "format: clang-format is not installed and could not be installed (apt-get install clang-format)" >&2
  exit 77  # the test suite counts this as skipped
fi
mapfile -t files < <(git ls-files --cached --others --exclude-standard 'src/*.cpp' 'src/*.hpp' 'src/*.in' 'kernels/*.hpp' 'tests/*.cpp' 'tests/*.hpp' 'perf/*.cpp' | grep -v '\.in$')
if [ "${1:-}" = "--check" ]; then
  bad=0
  for f in "${files[@]}"; do
    clang-format --style=file "$f" | cmp -s - "$f" || { echo "$f"; bad=1; }
  done
  exit $bad
fi
clang-format --style=file -i "${files[@]}"
