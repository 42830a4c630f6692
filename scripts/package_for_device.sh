#!/usr/bin/env bash
# Packages the CUDA build for a GPU machine that has no build tools of ours
# (no Kokkos, maybe another HDF5): the stripped cntdem and test binaries, the
# ctest files, the data the tests read (configs/, tests/data, tests/reference,
# tools/), the non-system shared libraries, and the runner
# perf/device/run_on_device.sh, into one folder:
#
#   scripts/package_for_device.sh [DEST]     (default DEST: <repo>/.devcarry)
#
# On the GPU machine: bash DEST/run_on_device.sh  (runs the whole test suite
# with every backend, the copy bandwidth, the ring on CUDA; see that script).
# The binaries keep the absolute paths of this build (ctest files, the
# CNTDEM_*_DIR macros); the runner recreates them there with a symbolic link.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dest=${1:-$root/.devcarry}
bash "$root/scripts/build.sh" --cuda            # everything: program and tests
bdir=${BUILD_DIR:-$root/build-cuda}
src=$(sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$bdir/CMakeCache.txt")
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
tree=$stage/tree
mkdir -p "$tree" "$stage/lib/always" "$stage/lib/fallback" "$stage/manifest"

# the source tree as committed (about 4 MB): the scenes, tables and references the program and
# the tests read, and the scripts the command-line and perf tests run
if git -C "$src" rev-parse --git-dir > /dev/null 2>&1; then
  (cd "$src" && git ls-files -z | xargs -0 cp --parents -a -t "$tree") || { echo "package: cannot copy the source files" >&2; exit 1; }
else
  for d in configs tools tests perf scripts; do cp -a "$src/$d" "$tree/$d"; done
fi
# binaries (stripped) and the ctest files, at the same place under the build dir
rel=${bdir#"$src"/}
[ "$rel" != "$bdir" ] || { echo "package: the build folder $bdir must lie inside the source $src" >&2; exit 1; }
mkdir -p "$tree/$rel/tests"
cp "$bdir/cntdem" "$tree/$rel/"
cp "$bdir/CTestTestfile.cmake" "$tree/$rel/"
cp "$bdir"/tests/CTestTestfile.cmake "$bdir"/tests/*_include.cmake "$bdir"/tests/*_tests.cmake "$tree/$rel/tests/"
bins=("$tree/$rel/cntdem")
for t in "$bdir"/tests/test_*; do
  [ -x "$t" ] && [ -f "$t" ] || continue
  cp "$t" "$tree/$rel/tests/"
  bins+=("$tree/$rel/tests/$(basename "$t")")
done
# the long stability cases' program, where it was built (perf/stability/run.sh)
if [ -x "$bdir/perf/bond_integrator_cases" ]; then
  mkdir -p "$tree/$rel/perf"
  cp "$bdir/perf/bond_integrator_cases" "$tree/$rel/perf/"
  bins+=("$tree/$rel/perf/bond_integrator_cases")
fi
strip --strip-unneeded "${bins[@]}"

# shared libraries: HDF5 (its header version is checked at run time, so the
# one we compiled against), toml++ and the CUDA runtime always travel; the rest
# is used from the GPU machine when it has it, else from lib/fallback
system_lib='^(libc|libm|libdl|libpthread|librt|libresolv|libutil|ld-linux-x86-64|linux-vdso|libstdc\+\+|libgcc_s)\.'
ldd "${bins[@]}" | awk '/=> \//{print $1, $3}' | sort -u | while read -r name path; do
  [[ "$name" =~ $system_lib ]] && continue
  case "$name" in
    libhdf5*|libsz.*|libaec.*|libtomlplusplus.*|libcudart.*) cp -L "$path" "$stage/lib/always/$name" ;;
    *) cp -L "$path" "$stage/lib/fallback/$name" ;;
  esac
done

echo "$src" > "$stage/manifest/source_dir"
echo "$rel" > "$stage/manifest/build_dir"
git -C "$src" describe --always --dirty > "$stage/manifest/git" 2>/dev/null || echo unknown > "$stage/manifest/git"
date -u +%Y-%m-%dT%H:%M:%SZ > "$stage/manifest/packaged"

mkdir -p "$dest"
rm -f "$dest/cntdem-cuda.tar.xz"
# one xz stream with a dictionary larger than a test binary: the binaries share most of their
# code, so the package shrinks from ~60 to ~27 MB (the device machine takes at most 64 MiB)
tar -C "$stage" -cf - tree lib manifest | xz -T1 --lzma2=preset=6,dict=384MiB > "$dest/cntdem-cuda.tar.xz"
cp "$root/perf/device/run_on_device.sh" "$root/perf/device/perf_on_device.sh" "$root/perf/device/fences_on_device.sh" "$dest/"
echo "packaged $(du -sh "$dest" | cut -f1) into $dest (source $src, build $rel, $(cat "$stage/manifest/git"))"
