#!/usr/bin/env bash
# cntdem set-up: installs the Debian packages the build needs and, when no
# installed Kokkos is found, builds Kokkos 3.4.01 (Serial + OpenMP) once from
# Debian's trilinos source package into a cache folder outside the clone.
# Idempotent: a second call only checks and returns.
#
#   CNTDEM_DEPS_DIR   where Kokkos is built/installed (default ~/.cache/cntdem)
#   Kokkos_ROOT       an installed Kokkos (3.4 or 4.x, with OpenMP) to use instead
set -euo pipefail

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
if [ -n "${Kokkos_ROOT:-}" ]; then
  [ -d "$Kokkos_ROOT" ] || { echo "[setup] error: Kokkos_ROOT=$Kokkos_ROOT is not a folder" >&2; exit 1; }
  log "using Kokkos_ROOT=$Kokkos_ROOT"; record "$Kokkos_ROOT"; exit 0
fi
if [ -f "$KOKKOS_PREFIX/.complete" ]; then
  record "$KOKKOS_PREFIX"; exit 0
fi
for base in ${CMAKE_PREFIX_PATH//:/ } /usr/local /opt/kokkos /opt; do
  cfg=$(find "$base" -maxdepth 5 -name KokkosConfigCommon.cmake 2>/dev/null | head -n 1 || true)
  if [ -n "$cfg" ] && grep -q "OPENMP" "$cfg"; then
    prefix=$(cd "$(dirname "$cfg")/../../.." && pwd)
    log "using the installed Kokkos at $prefix"; record "$prefix"; exit 0
  fi
done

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

mkdir -p "$DEPS_DIR/src"
cd "$DEPS_DIR/src"
if [ ! -d kokkos-3.4.01 ]; then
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
fi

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
