#!/usr/bin/env bash
# After run_on_device.sh has unpacked the package on the GPU machine (it
# leaves /tmp/cntdem-device): a few scenes on --backend cuda with their
# run records copied to $OUT (default ./device-out): the network at 300 K
# (configs/network_300K.toml) at CNTDEM_NETWORK_ELEMENTS (default 1e6)
# elements for CNTDEM_NETWORK_STEPS steps, the film of spanning tubes that
# fails in tension, the thermal chain, and the tensile fracture.
#   bash perf/device/scenes_on_device.sh
set -uo pipefail
work=/tmp/cntdem-device
[ -d "$work" ] || { echo "no unpacked package in $work: run perf/device/run_on_device.sh first"; exit 1; }
out=${OUT:-$PWD/device-out}
mkdir -p "$out"
src=$(cat "$work/manifest/source_dir")
rel=$(cat "$work/manifest/build_dir")
bin=$src/$rel/cntdem
export LD_LIBRARY_PATH="$work/lib/always:$work/lib/extra${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
cfg=${CNTDEM_CONFIGS:-$src/configs}  # the scenes: the package's, or a folder given
run() {  # name, timeout, args...
  local name=$1 limit=$2
  shift 2
  local t0=$SECONDS
  timeout "$limit" "$bin" run --backend cuda --quiet --no-plots --overwrite --out "$work/$name" "$@" > "$out/$name.log" 2>&1
  local rc=$?
  cp "$work/$name/run.json" "$out/$name.run.json" 2>/dev/null
  echo "$name: rc $rc, $((SECONDS - t0)) s"
}
n=${CNTDEM_NETWORK_ELEMENTS:-1000000}
steps=${CNTDEM_NETWORK_STEPS:-4000}
run network_cuda 300 "${CNTDEM_NETWORK_SCENE:-$cfg/network_300K.toml}" --set generator.elements="$n" --set "stage[0].steps=$steps" \
  --set output.thermo_every=1000 --set output.frame_every=0 --set output.h5md=false --set output.lammps_dump=false
run film_tension_cuda 120 "$cfg/film_tension.toml"
run thermal_chain_cuda 120 "$cfg/thermal_chain.toml"
run tensile_fracture_cuda 60 "$cfg/tensile_fracture.toml"
python3 - "$out" <<'PY'
import json, sys, glob, os
for f in sorted(glob.glob(os.path.join(sys.argv[1], "*_cuda.run.json"))):
    r = json.load(open(f))
    extra = {}
    if "tension" in r: extra = {k: r["tension"].get(k) for k in ("modulus_GPa", "strength_GPa")}
    if "thermostat" in r: extra.update({"T_trans": r["thermostat"]["mean_translational_K"], "T_rot": r["thermostat"]["mean_rotational_K"]})
    if r.get("analysis", {}).get("type") == "bundles": extra.update({"bundles": r["analysis"].get("final", {}).get("bundles")})
    print(os.path.basename(f), r.get("status"), "elements", r.get("elements"), "steps", r.get("steps"),
          "wall", r.get("wall_time_s"), "element-steps/s", r.get("element_steps_per_s"), extra)
PY
