#!/usr/bin/env bash
# The whole test suite: set-up, build, then ctest (prints its summary line).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh"
export OMP_PROC_BIND=${OMP_PROC_BIND:-false}
cd "${BUILD_DIR:-$root/build}"
ctest --output-on-failure -j"${CNTDEM_JOBS:-$(nproc)}" "$@"
