#!/usr/bin/env bash
# On the GPU machine, from the repo root: the step time of small systems on CUDA (the paper's ring
# and the 10^3-element film, paper model) for two or more packages made by
# scripts/package_for_device.sh, in alternating rounds (A B A B ...) so that a drift of the card's
# speed does not favour one of them. Prints one line per run and a table of medians; writes
# $OUT/small_steps.md.
#   bash perf/device/small_steps_on_device.sh [ROUNDS] PACKAGE_DIR...
set -uo pipefail
rounds=$1; shift
final=${OUT:-$PWD/device-out}; mkdir -p "$final"
w=/tmp/cntdem-device
log=$final/small_steps.log; : > "$log"
step_us() {  # run.json -> microseconds per step of the loop
  python3 -c "import json,sys; r=json.load(open(sys.argv[1])); print(f\"{r['loop_time_s'] / r['steps'] * 1e6:.2f} {r['final']['total_energy_eV']:.12g}\")" "$1"
}
for ((k = 1; k <= rounds; ++k)); do
  for pkg in "$@"; do
    CNTDEM_DEVICE_STEPS=none bash "$pkg/run_on_device.sh" > /tmp/small_unpack.log 2>&1 || { cat /tmp/small_unpack.log; exit 1; }
    export LD_LIBRARY_PATH=$w/lib/always:$w/lib/extra
    bin=$(cat $w/manifest/source_dir)/$(cat $w/manifest/build_dir)/cntdem
    git=$(cat $w/manifest/git)
    q=(--backend cuda --quiet --no-plots --overwrite --set output.h5md=false --set output.lammps_dump=false --set output.checkpoint=false)
    "$bin" run "${q[@]}" --out /tmp/small_ring > /dev/null 2>&1 && echo "ring $git round $k $(step_us /tmp/small_ring/run.json)" | tee -a "$log"
    "$bin" run configs/film.toml "${q[@]}" --set generator.elements=1000 --set model.preset=paper --set 'stage[0].steps=5000' --out /tmp/small_film \
      > /dev/null 2>&1 && echo "film-1e3 $git round $k $(step_us /tmp/small_film/run.json)" | tee -a "$log"
  done
done
python3 - "$log" > "$final/small_steps.md" << 'EOF'
import statistics, sys
rows = {}
for line in open(sys.argv[1]):
    scene, git, _, _, us, e = line.split()
    rows.setdefault((scene, git), []).append((float(us), e))
print("| scene | git | runs | median µs a step | min | E_total (eV) |\n|---|---|---|---|---|---|")
for (scene, git), v in rows.items():
    us = [u for u, _ in v]
    print(f"| {scene} | {git} | {len(us)} | {statistics.median(us):.2f} | {min(us):.2f} | {v[-1][1]} |")
EOF
nvidia-smi -L | tee -a "$final/small_steps.md"
cat "$final/small_steps.md"
