#!/usr/bin/env bash
# Builds cntdem and its test suite with AddressSanitizer and
# UndefinedBehaviorSanitizer (-O1 -g, assertions on) in a separate build
# folder (build-asan/, against the same installed Kokkos, which itself stays
# uninstrumented; Serial and OpenMP backends) and runs the suite under them.
# Any report fails its test: UBSan is made fatal, ASan aborts on the first
# error, LeakSanitizer reports leaks at exit.
#   BUILD_DIR   build folder (default: build-asan)
#   CNTDEM_JOBS parallel build and test jobs (default: nproc)
# Extra arguments go to ctest, e.g. -E 'accuracy_quick' to leave out tests
# that are long by nature, or -R Restart to run a few.
# Results of a run are recorded in perf/results/sanitizers.md.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup.sh"
BUILD_DIR=${BUILD_DIR:-$root/build-asan}
DEPS_DIR=${CNTDEM_DEPS_DIR:-$HOME/.cache/cntdem}
kokkos=$(cat "$DEPS_DIR/kokkos_root")
jobs=${CNTDEM_JOBS:-$(nproc)}
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ]; then
  # RelWithDebInfo's own -O2 -DNDEBUG replaced by -O1 -g: asserts stay on
  cmake -S "$root" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DKokkos_ROOT="$kokkos" \
    -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
fi
log="$BUILD_DIR/build.log"
if ! cmake --build "$BUILD_DIR" -j"$jobs" > "$log" 2>&1; then
  grep -E "error|Error" "$log" | head -40 >&2 || true
  echo "sanitizer build failed; the full log is $log" >&2
  exit 1
fi
export OMP_PROC_BIND=${OMP_PROC_BIND:-false}
# halt on the first report so that ctest sees a failure; symbolised stacks
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# leaks inside HDF5's own error paths (see the file for why they are not ours)
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$root/scripts/lsan.supp:print_suppressions=1}
cd "$BUILD_DIR"
ctest --output-on-failure -j"$jobs" --timeout 1200 "$@"
