#!/usr/bin/env bash
# Configure (once) and build cntdem into build/. Runs the set-up first, so a
# fresh machine gets its Debian packages and Kokkos on first use.
#   BUILD_DIR   build folder (default: build)
#   CNTDEM_JOBS parallel build jobs (default: nproc)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup.sh"
BUILD_DIR=${BUILD_DIR:-$root/build}
DEPS_DIR=${CNTDEM_DEPS_DIR:-$HOME/.cache/cntdem}
kokkos=${Kokkos_ROOT:-$DEPS_DIR/kokkos-3.4.01-openmp}
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DKokkos_ROOT="$kokkos" "$@" >/dev/null
fi
cmake --build "$BUILD_DIR" -j"${CNTDEM_JOBS:-$(nproc)}" 2>&1 | grep -vE "^\[ *[0-9]+%\]|^Consolidate|^Scanning|^Built target" || true
test -x "$BUILD_DIR/cntdem" || { echo "build failed" >&2; exit 1; }
