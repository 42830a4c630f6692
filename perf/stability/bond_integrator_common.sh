# Shared by perf/stability/case0[1-5]_*.sh: builds bond_integrator_cases, runs
# one case on every backend compiled in (or those named), and writes
# perf/results/stability_<name>.md with the machine and the command.
# usage (from a case script): run_bond_integrator_case <case> <name> <title> [--quick] [backend ...]
# CNTDEM_SKIP_BUILD=1 uses the binaries already in the build folder (e.g. on
# another machine; then name the backends).
run_bond_integrator_case() {
  local case=$1 name=$2 title=$3
  shift 3
  local root
  root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
  local quick="" backends=()
  for a in "$@"; do
    if [ "$a" = "--quick" ]; then quick="--quick"; else backends+=("$a"); fi
  done
  [ -n "${CNTDEM_SKIP_BUILD:-}" ] || bash "$root/scripts/build.sh" cntdem bond_integrator_cases >&2
  local build=${BUILD_DIR:-$root/build}
  # CNTDEM_BACKENDS="serial openmp" picks them when the script gets none (perf/stability/run.sh passes none)
  if [ ${#backends[@]} -eq 0 ] && [ -n "${CNTDEM_BACKENDS:-}" ]; then read -r -a backends <<< "$CNTDEM_BACKENDS"; fi
  if [ ${#backends[@]} -eq 0 ]; then mapfile -t backends < <("$build/cntdem" backends | awk '{print $1}'); fi  # first word: the name
  local out=$root/perf/results/stability_${name}${quick:+_quick}.md
  mkdir -p "$root/perf/results"
  export OMP_PROC_BIND=false OMP_WAIT_POLICY=passive
  local rc=0
  {
    echo "# Stability ${title}"
    echo
    echo "Machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; $(uname -sr)."
    echo "Git: $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo "${CNTDEM_GIT:-unknown}")$(git -C "$root" diff --quiet 2>/dev/null || echo -dirty); date: $(date -u +%Y-%m-%dT%H:%M:%SZ)."
    echo "Command: \`perf/stability/$(basename "$0") ${quick} ${backends[*]}\` (program: perf/stability/bond_integrator_cases.cpp, measurements: tests/stability_cases.hpp)."
    echo
    for b in "${backends[@]}"; do
      "$build/perf/bond_integrator_cases" "$case" --backend "$b" $quick || rc=1
    done
  } > "$out.tmp"
  mv "$out.tmp" "$out"
  echo "wrote $out" >&2
  return $rc
}
