#!/usr/bin/env bash
# Configure (once) and build cntdem into build/. Runs the set-up first, so a
# fresh machine gets its Debian packages and Kokkos on first use.
#   BUILD_DIR   build folder (default: build)
#   CNTDEM_JOBS parallel build jobs (default: nproc)
# Arguments: the targets to build (default: all, i.e. the program and the tests).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup.sh"
BUILD_DIR=${BUILD_DIR:-$root/build}
DEPS_DIR=${CNTDEM_DEPS_DIR:-$HOME/.cache/cntdem}
kokkos=$(cat "$DEPS_DIR/kokkos_root")   # chosen by setup.sh
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DKokkos_ROOT="$kokkos" >/dev/null
fi
targets=()
for t in "$@"; do targets+=(--target "$t"); done
log="$BUILD_DIR/build.log"
if ! cmake --build "$BUILD_DIR" -j"${CNTDEM_JOBS:-$(nproc)}" "${targets[@]}" > "$log" 2>&1; then
  grep -E "error|Error" "$log" | head -40 >&2 || true
  echo "build failed; the full log is $log" >&2
  exit 1
fi
