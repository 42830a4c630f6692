#!/usr/bin/env bash
# Configure (once) and build cntdem into build/. Runs the set-up first, so a
# fresh machine gets its Debian packages and Kokkos on first use.
#   BUILD_DIR   build folder (default: build, or build-cuda with --cuda)
#   CNTDEM_JOBS parallel build jobs (default: nproc)
# Arguments: [--cuda] then the targets to build (default: all, i.e. the
# program and the tests).
#   --cuda      the GPU build: one binary with Serial, OpenMP and CUDA, compiled
#               by nvcc through Kokkos' nvcc_wrapper against the CUDA Kokkos of
#               `scripts/setup.sh --cuda` (sm_90 unless CNTDEM_CUDA_ARCH says
#               otherwise). Pick the backend at run time: cntdem run --backend cuda
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cuda=0
if [ "${1:-}" = "--cuda" ]; then cuda=1; shift; fi
DEPS_DIR=${CNTDEM_DEPS_DIR:-$HOME/.cache/cntdem}
configure=()
if [ "$cuda" = 1 ]; then
  bash "$root/scripts/setup.sh" --cuda
  BUILD_DIR=${BUILD_DIR:-$root/build-cuda}
  kokkos=$(cat "$DEPS_DIR/kokkos_root_cuda")   # chosen by setup.sh --cuda
  nvcc=""
  if [ -n "${CUDA_HOME:-}" ] && [ -x "$CUDA_HOME/bin/nvcc" ]; then nvcc="$CUDA_HOME/bin/nvcc"
  elif command -v nvcc >/dev/null 2>&1; then nvcc=$(command -v nvcc)
  else nvcc=/usr/local/cuda/bin/nvcc
  fi
  export PATH="$(dirname "$nvcc"):$PATH"   # nvcc_wrapper calls nvcc from PATH
  sm=$(cat "$kokkos/.cuda_arch" 2>/dev/null || echo sm_90)
  wrapper="$kokkos/bin/nvcc_wrapper"
  [ -x "$wrapper" ] || { echo "build: $wrapper not found (a Kokkos_CUDA_ROOT without nvcc_wrapper needs CMAKE_CXX_COMPILER set by hand)" >&2; exit 1; }
  configure=(-DCMAKE_CXX_COMPILER="$wrapper" -DCMAKE_CXX_FLAGS="-arch=$sm" -DCMAKE_CXX_EXTENSIONS=OFF)
else
  bash "$root/scripts/setup.sh"
  BUILD_DIR=${BUILD_DIR:-$root/build}
  kokkos=$(cat "$DEPS_DIR/kokkos_root")   # chosen by setup.sh
fi
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DKokkos_ROOT="$kokkos" "${configure[@]}" >/dev/null
fi
targets=()
for t in "$@"; do targets+=(--target "$t"); done
log="$BUILD_DIR/build.log"
if ! cmake --build "$BUILD_DIR" -j"${CNTDEM_JOBS:-$(nproc)}" "${targets[@]}" > "$log" 2>&1; then
  grep -E "error|Error" "$log" | head -40 >&2 || true
  echo "build failed; the full log is $log" >&2
  exit 1
fi
