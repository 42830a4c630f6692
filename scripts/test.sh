#!/usr/bin/env bash
# The whole test suite: set-up, build, then ctest (prints its summary line).
#
# Where nvcc is found (CUDA_HOME, PATH or /usr/local/cuda), the CUDA
# configuration (build-cuda/: Serial + OpenMP + CUDA in one binary) is compiled
# as well, so the GPU path cannot rot on a machine without a GPU. Without a GPU
# only the program and the backend-parity test are built there (together they
# instantiate every kernel for Kokkos::Cuda; compiling all test binaries with
# nvcc would take CI past half an hour on 2 cores; CNTDEM_CUDA_CI_TARGETS
# widens it, e.g. "cntdem kokkos_tests") and none of them runs: Kokkos cannot
# start a CUDA build without a GPU. Where CUDA finds a GPU, the CUDA build is
# complete and its whole suite runs too (every Kokkos test on Kokkos::Cuda).
#   CNTDEM_CUDA=0  skip the CUDA configuration;  =1  fail if nvcc is missing
# Arguments go to ctest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh"
# Test-only Debian packages (setup.sh installs what the build needs), the same
# way setup.sh installs its own: lammps (lmp), so that cli_lammps_dump reads
# trajectory.dump with LAMMPS itself (about 26 packages, 95 MB installed).
TEST_PKGS="lammps"
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
missing=""
for p in $TEST_PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  echo "[test] installing test-only Debian packages:$missing"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null
fi
export OMP_PROC_BIND=${OMP_PROC_BIND:-false}
(cd "${BUILD_DIR:-$root/build}" && ctest --output-on-failure -j"${CNTDEM_JOBS:-$(nproc)}" "$@")

want=${CNTDEM_CUDA:-auto}
[ "$want" = 0 ] && exit 0
if [ -n "${CUDA_HOME:-}" ] && [ -x "$CUDA_HOME/bin/nvcc" ] || command -v nvcc >/dev/null 2>&1 || [ -x /usr/local/cuda/bin/nvcc ]; then
  :
else
  [ "$want" = 1 ] && { echo "test: CNTDEM_CUDA=1 but nvcc was not found" >&2; exit 1; }
  echo "test: no nvcc here; the CUDA configuration is not built"
  exit 0
fi
t0=$(date +%s)
cuda_dir=$root/build-cuda
BUILD_DIR=$cuda_dir bash "$root/scripts/build.sh" --cuda ${CNTDEM_CUDA_CI_TARGETS:-cntdem test_backend_parity}
if "$cuda_dir/cntdem" backends | grep -q '^cuda .*compute capability'; then
  BUILD_DIR=$cuda_dir bash "$root/scripts/build.sh" --cuda
  echo "test: CUDA build compiled ($(( $(date +%s) - t0 )) s); a GPU is here: running its suite"
  (cd "$cuda_dir" && ctest --output-on-failure -j"${CNTDEM_JOBS:-$(nproc)}" "$@")
else
  echo "test: CUDA build compiled ($(( $(date +%s) - t0 )) s): build-cuda/cntdem and test_backend_parity;" \
       "no GPU here, so its tests did not run ($("$cuda_dir/cntdem" backends | sed -n 's/^cuda *//p'))"
fi
