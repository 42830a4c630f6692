#!/usr/bin/env bash
# On the GPU machine, after run_on_device.sh has unpacked the package
# (/tmp/cntdem-device): what per-kernel fences cost on CUDA. The same runs
# with --profile (every kernel group fenced and timed) and without (no fence
# per kernel; the loop timed as a whole), alternating, on the paper's ring
# and on films of 10^3 and 10^5 elements; then the --mib check against the
# card's free memory. Writes $OUT/fences_cuda.md (and the run records).
#   CNTDEM_DEADLINE  epoch seconds to stop starting new runs (default: +500 s)
set -uo pipefail
out=${OUT:-$PWD/device-out}
mkdir -p "$out"
work=/tmp/cntdem-device
src=$(cat "$work/manifest/source_dir")
rel=$(cat "$work/manifest/build_dir")
bin=$src/$rel/cntdem
export LD_LIBRARY_PATH="$work/lib/always:$work/lib/extra${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
deadline=${CNTDEM_DEADLINE:-$(( $(date +%s) + 500 ))}
film="$src/configs/film.toml"
rows=()
one() {  # name, profile flag, args...
  local name=$1 flag=$2; shift 2
  [ "$(date +%s)" -lt "$deadline" ] || { rows+=("| $name | $flag | (deadline) | | |"); return; }
  local dir=$out/fence_${name}_${flag}
  timeout 200 "$bin" run "$@" --backend cuda --quiet --no-plots --overwrite --out "$dir" $([ "$flag" = profile ] && echo --profile) \
    > "$dir.log" 2>&1
  rows+=("$(python3 - "$dir/run.json" "$name" "$flag" <<'PY'
import json, sys
try:
    r = json.load(open(sys.argv[1]))
    steps = max(r["steps_this_run"], 1)
    print(f"| {sys.argv[2]} | {sys.argv[3]} | {r['elements']} | {r['loop_time_s']:.3f} s, {1e6 * r['loop_time_s'] / steps:.1f} us/step | {r['element_steps_per_s']:.3e} |")
except Exception as e:
    print(f"| {sys.argv[2]} | {sys.argv[3]} | failed: {e} | | |")
PY
)")
}
for pair in 1 2; do
  for flag in plain profile; do
    one film1e3 $flag "$film" --set generator.elements=1000 --set stage[0].steps=5000 --set output.h5md=false --set output.checkpoint=false
    one film1e5 $flag "$film" --set generator.elements=100000 --set stage[0].steps=500 --set output.h5md=false --set output.checkpoint=false
  done
done
for flag in plain profile; do one ring $flag; done
{
  echo "# Per-kernel fences on CUDA: --profile against none"
  echo
  echo "$(nvidia-smi --query-gpu=name,driver_version --format=csv,noheader 2>/dev/null); package $(cat "$work/manifest/git")"
  echo
  echo "| scene | mode | elements | step loop | element-steps/s |"
  echo "| --- | --- | --- | --- | --- |"
  printf '%s\n' "${rows[@]}"
  echo
  echo "bandwidth --mib far beyond the card (must be refused before allocating):"
  echo '```'
  "$bin" bandwidth --backend cuda --mib 65536 --reps 1 2>&1 | tail -2
  echo '```'
} > "$out/fences_cuda.md"
cat "$out/fences_cuda.md"
