#!/usr/bin/env bash
# cntdem set-up: installs the Debian packages the build needs and, when no
# installed Kokkos is found, builds Kokkos 3.4.01 (Serial + OpenMP) once from
# Debian's trilinos source package into a cache folder outside the clone.
# Idempotent: a second call only checks and returns.
#
#   scripts/setup.sh          the CPU Kokkos (Serial + OpenMP)
#   scripts/setup.sh --cuda   also a CUDA + OpenMP + Serial Kokkos for the GPU
#                             build (needs nvcc; see "CUDA" below)
#
#   CNTDEM_DEPS_DIR   where Kokkos is built/installed (default ~/.cache/cntdem)
#   Kokkos_ROOT       an installed Kokkos (3.4 or 4.x, with OpenMP) to use instead
#   Kokkos_CUDA_ROOT  an installed Kokkos with CUDA to use for --cuda instead
#   CNTDEM_CUDA_ARCH  Kokkos GPU architecture for --cuda (default HOPPER90 = sm_90, the H100)
#   CUDA_HOME         CUDA toolkit (default: nvcc on PATH, else /usr/local/cuda)
set -euo pipefail

SCRIPT_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
WANT_CUDA=0
for a in "$@"; do
  case "$a" in
    --cuda) WANT_CUDA=1 ;;
    *) echo "[setup] error: unknown option $a (allowed: --cuda)" >&2; exit 2 ;;
  esac
done

DEPS_DIR=${CNTDEM_DEPS_DIR:-$HOME/.cache/cntdem}
KOKKOS_PREFIX="$DEPS_DIR/kokkos-3.4.01-openmp"
PKGS="g++ cmake make pkg-config libeigen3-dev libhdf5-dev libtomlplusplus-dev
      nlohmann-json3-dev libgtest-dev googletest dpkg-dev xz-utils
      python3 python3-numpy python3-matplotlib python3-h5py"

log() { echo "[setup] $*"; }
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"

missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  log "installing Debian packages:$missing"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null
fi

# The Kokkos to build against is recorded in $DEPS_DIR/kokkos_root for
# scripts/build.sh. An installed one wins: Kokkos_ROOT, or one that CMake
# would find under CMAKE_PREFIX_PATH, /usr/local or /opt, if it has OpenMP
# (Debian's libtrilinos-kokkos-dev is Serial-only and is skipped).
mkdir -p "$DEPS_DIR"
record() { echo "$1" > "$DEPS_DIR/kokkos_root"; }
# Returns 0 when an installed or already built CPU Kokkos was recorded.
choose_cpu_kokkos() {
  if [ -n "${Kokkos_ROOT:-}" ]; then
    [ -d "$Kokkos_ROOT" ] || { echo "[setup] error: Kokkos_ROOT=$Kokkos_ROOT is not a folder" >&2; exit 1; }
    log "using Kokkos_ROOT=$Kokkos_ROOT"; record "$Kokkos_ROOT"; return 0
  fi
  if [ -f "$KOKKOS_PREFIX/.complete" ]; then
    record "$KOKKOS_PREFIX"; return 0
  fi
  local base cfg prefix
  for base in ${CMAKE_PREFIX_PATH:+${CMAKE_PREFIX_PATH//:/ }} /usr/local /opt/kokkos /opt; do
    cfg=$(find "$base" -maxdepth 5 -name KokkosConfigCommon.cmake 2>/dev/null | head -n 1 || true)
    if [ -n "$cfg" ] && grep -q "OPENMP" "$cfg" && ! grep -q "CUDA" "$cfg"; then
      prefix=$(cd "$(dirname "$cfg")/../../.." && pwd)
      log "using the installed Kokkos at $prefix"; record "$prefix"; return 0
    fi
  done
  return 1
}

# Add deb-src entries derived from the machine's own Debian entries (never a
# hard-coded mirror): copy each deb822 stanza signed by the Debian archive key
# with Types: deb-src, or each one-line 'deb' line as 'deb-src'.
ensure_deb_src() {
  if apt-get source --print-uris trilinos >/dev/null 2>&1; then return; fi
  local out=/etc/apt/sources.list.d/cntdem-deb-src.sources
  log "adding deb-src entries derived from the existing Debian sources -> $out"
  local tmp; tmp=$(mktemp)
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    [ "$f" = "$out" ] && continue
    awk 'BEGIN{RS="";ORS="\n\n"} /debian-archive-keyring/ && /Types:[^\n]*deb/ {
           sub(/Types:[^\n]*/, "Types: deb-src"); print }' "$f" >> "$tmp"
  done
  if [ -f /etc/apt/sources.list ]; then
    grep -E '^deb[[:space:]]' /etc/apt/sources.list | grep -E 'debian' |
      sed -E 's/^deb[[:space:]]/deb-src /' > "$tmp.list" || true
    [ -s "$tmp.list" ] && $SUDO cp "$tmp.list" /etc/apt/sources.list.d/cntdem-deb-src.list
  fi
  [ -s "$tmp" ] && $SUDO cp "$tmp" "$out"
  rm -f "$tmp" "$tmp.list"
  $SUDO apt-get update -qq
}

# Kokkos 3.4.01 source from Debian's trilinos source package, once.
fetch_kokkos_source() {
  mkdir -p "$DEPS_DIR/src"
  cd "$DEPS_DIR/src"
  [ -d kokkos-3.4.01 ] && return 0
  ensure_deb_src
  log "downloading Debian's trilinos source package (about 165 MB, once)"
  apt-get source --download-only -qq trilinos
  orig=$(ls trilinos_*.orig.tar.* | head -1)
  log "extracting packages/kokkos from $orig"
  tar -xf "$orig" --wildcards '*/packages/kokkos/*'
  kdir=$(find . -maxdepth 3 -type d -path '*/packages/kokkos' | head -n 1)
  [ -n "$kdir" ] || { echo "[setup] error: packages/kokkos not found in $orig" >&2; exit 1; }
  mv "$kdir" kokkos-3.4.01
  rm -rf "$(echo "$kdir" | cut -d/ -f2)"
}

if ! choose_cpu_kokkos; then
  fetch_kokkos_source
  cd "$DEPS_DIR/src"
  log "building Kokkos (Serial + OpenMP) into $KOKKOS_PREFIX"
  rm -rf build-kokkos-openmp
  cmake -S kokkos-3.4.01 -B build-kokkos-openmp -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_INSTALL_PREFIX="$KOKKOS_PREFIX" -DCMAKE_CXX_STANDARD=17 \
    -DKokkos_ENABLE_SERIAL=ON -DKokkos_ENABLE_OPENMP=ON -DBUILD_SHARED_LIBS=OFF \
    -DCMAKE_POSITION_INDEPENDENT_CODE=ON -DKokkos_ENABLE_TESTS=OFF >/dev/null
  cmake --build build-kokkos-openmp -j"$(nproc)" >/dev/null
  cmake --install build-kokkos-openmp >/dev/null
  touch "$KOKKOS_PREFIX/.complete"
  record "$KOKKOS_PREFIX"
  log "Kokkos ready"
fi
[ "$WANT_CUDA" = 1 ] || exit 0

# --- CUDA --------------------------------------------------------------------
# A second Kokkos with CUDA + OpenMP + Serial, so one cntdem binary carries all
# three. Kokkos 3.4.01 needs three small fixes for CUDA 13 and the H100
# (scripts/kokkos-3.4.01-cuda13.patch, applied to a copy of the source):
# cudaMemPrefetchAsync's CUDA-13 signature, no CUDA half_t specialisation from
# CUDA 13 on, and the HOPPER90 (sm_90) architecture. nvcc_wrapper defaults to
# sm_35, which CUDA 13 rejects, so the architecture flag is passed at configure.
record_cuda() { echo "$1" > "$DEPS_DIR/kokkos_root_cuda"; }
if [ -n "${Kokkos_CUDA_ROOT:-}" ]; then
  [ -d "$Kokkos_CUDA_ROOT" ] || { echo "[setup] error: Kokkos_CUDA_ROOT=$Kokkos_CUDA_ROOT is not a folder" >&2; exit 1; }
  log "using Kokkos_CUDA_ROOT=$Kokkos_CUDA_ROOT"; record_cuda "$Kokkos_CUDA_ROOT"; exit 0
fi
nvcc=""
if [ -n "${CUDA_HOME:-}" ] && [ -x "$CUDA_HOME/bin/nvcc" ]; then nvcc="$CUDA_HOME/bin/nvcc"
elif command -v nvcc >/dev/null 2>&1; then nvcc=$(command -v nvcc)
elif [ -x /usr/local/cuda/bin/nvcc ]; then nvcc=/usr/local/cuda/bin/nvcc
fi
[ -n "$nvcc" ] || { echo "[setup] error: --cuda: nvcc not found (set CUDA_HOME, or put nvcc on PATH)" >&2; exit 1; }
CUDA_ARCH=${CNTDEM_CUDA_ARCH:-HOPPER90}
case "$CUDA_ARCH" in
  HOPPER90) SM=sm_90 ;; AMPERE80) SM=sm_80 ;; AMPERE86) SM=sm_86 ;; VOLTA70) SM=sm_70 ;; TURING75) SM=sm_75 ;;
  *) echo "[setup] error: CNTDEM_CUDA_ARCH=$CUDA_ARCH: allowed HOPPER90, AMPERE80, AMPERE86, TURING75, VOLTA70" >&2; exit 1 ;;
esac
CUDA_PREFIX="$DEPS_DIR/kokkos-3.4.01-cuda-$SM"
if [ -f "$CUDA_PREFIX/.complete" ]; then record_cuda "$CUDA_PREFIX"; exit 0; fi
fetch_kokkos_source
cd "$DEPS_DIR/src"
patch_file="$SCRIPT_DIR/kokkos-3.4.01-cuda13.patch"
log "patching a copy of Kokkos 3.4.01 for CUDA 13 ($patch_file)"
rm -rf kokkos-3.4.01-cuda13
cp -a kokkos-3.4.01 kokkos-3.4.01-cuda13
patch -s -p1 -d kokkos-3.4.01-cuda13 < "$patch_file"
log "building Kokkos (CUDA $SM + OpenMP + Serial, $("$nvcc" --version | sed -n 's/.*release \([0-9.]*\).*/\1/p')) into $CUDA_PREFIX"
export PATH="$(dirname "$nvcc"):$PATH"
t0=$(date +%s)
rm -rf build-kokkos-cuda
cmake -S kokkos-3.4.01-cuda13 -B build-kokkos-cuda -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_COMPILER="$DEPS_DIR/src/kokkos-3.4.01-cuda13/bin/nvcc_wrapper" -DCMAKE_CXX_FLAGS="-arch=$SM" \
  -DCMAKE_INSTALL_PREFIX="$CUDA_PREFIX" -DCMAKE_CXX_STANDARD=17 \
  -DKokkos_ENABLE_SERIAL=ON -DKokkos_ENABLE_OPENMP=ON -DKokkos_ENABLE_CUDA=ON -DKokkos_ENABLE_CUDA_LAMBDA=ON \
  -DKokkos_ARCH_"$CUDA_ARCH"=ON -DBUILD_SHARED_LIBS=OFF \
  -DCMAKE_POSITION_INDEPENDENT_CODE=ON -DKokkos_ENABLE_TESTS=OFF > build-kokkos-cuda.log 2>&1 &&
  cmake --build build-kokkos-cuda -j"${CNTDEM_JOBS:-$(nproc)}" >> build-kokkos-cuda.log 2>&1 &&
  cmake --install build-kokkos-cuda >> build-kokkos-cuda.log 2>&1 ||
  { tail -n 40 build-kokkos-cuda.log >&2; echo "[setup] error: the CUDA Kokkos build failed; log: $DEPS_DIR/src/build-kokkos-cuda.log" >&2; exit 1; }
echo "$SM" > "$CUDA_PREFIX/.cuda_arch"
touch "$CUDA_PREFIX/.complete"
record_cuda "$CUDA_PREFIX"
log "CUDA Kokkos ready ($(( $(date +%s) - t0 )) s)"
