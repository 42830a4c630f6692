#!/usr/bin/env bash
# The thermostat's accuracy and cost: configs/thermal_chain.toml (a free
# 100-element tube in a 300 K bath) at several time steps and both force
# precisions, each run over the same simulated time (180 ps, 900 damping
# times), side by side. Reports the mean translational and rotational
# temperatures against the bath, the stored bond energy per bond against its
# equipartition value 3 kT (six quadratic terms), and the cost.
# Writes perf/results/thermal_accuracy_cpu.{json,md}.
# Usage: perf/thermal_accuracy.sh [threads]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh" cntdem >&2
bin=${BUILD_DIR:-$root/build}/cntdem
threads=${1:-1}
out=$root/perf/results
mkdir -p "$out"
runs=()
for setting in "0.5 double" "0.3 double" "0.2 double" "0.1 double" "0.1 mixed" "0.3 mixed"; do
  set -- $setting
  safety=$1 precision=$2
  steps=$(/usr/bin/python3 -c "print(round(100000 * 0.1 / $safety))")
  every=$(/usr/bin/python3 -c "print(max(1, round(100 * 0.1 / $safety)))")
  dir=$root/out/perf-thermal-$safety-$precision
  "$bin" run "$root/configs/thermal_chain.toml" --threads "$threads" --out "$dir" --quiet --no-plots --overwrite \
    --set time.safety="$safety" --set "stage[0].steps=$steps" --set output.thermo_every="$every" \
    --set output.h5md=false --set output.lammps_dump=false --set precision.forces="$precision"
  runs+=("$safety|$precision|$dir")
done
/usr/bin/python3 - "$out" "${runs[@]}" <<'PY'
import json, sys, platform, subprocess
out, runs = sys.argv[1], sys.argv[2:]
kB = 1.380649e-23 / 1.602176634e-19
rows = []
for r in runs:
    safety, precision, d = r.split("|")
    rec = json.load(open(f"{d}/run.json"))
    th = rec["thermostat"]
    # E_bond from the thermo log, over the same settled window as the temperatures
    cols, vals = None, []
    for line in open(f"{d}/thermo.log"):
        if line.startswith("#"):
            if cols is None and "step" in line:
                cols = line[1:].split()
            continue
        v = line.split()
        if cols and len(v) == len(cols):
            vals.append(dict(zip(cols, map(float, v))))
    t0 = th["mean_from_time_ps"]
    eb = [v["E_bond[eV]"] for v in vals if v["time[ps]"] >= t0]
    bonds = 99
    rows.append({
        "safety": float(safety), "precision": precision, "dt_fs": rec.get("dt_ps", 0) * 1000,
        "steps": rec["steps"], "samples": th["samples"],
        "T_trans_K": th["mean_translational_K"], "T_rot_K": th["mean_rotational_K"],
        "bond_energy_per_bond_over_3kT": (sum(eb) / len(eb)) / (bonds * 3 * kB * 300) if eb else None,
        "wall_s": rec["wall_time_s"], "element_steps_per_s": rec["element_steps_per_s"],
        "simulated_ps_per_wall_s": rec["simulated_time_ps"] / rec["wall_time_s"],
    })
git = subprocess.run(["git", "-C", sys.path[0] or ".", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), platform.processor())
json.dump({"cpu": cpu, "git": git, "rows": rows}, open(f"{out}/thermal_accuracy_cpu.json", "w"), indent=1)
with open(f"{out}/thermal_accuracy_cpu.md", "w") as f:
    f.write("# Thermostat accuracy and cost (configs/thermal_chain.toml)\n\n")
    f.write(f"CPU: {cpu}; git {git}; command: `perf/thermal_accuracy.sh`. A free 100-element tube, bath 300 K, "
            "tau 0.2 ps, 180 ps per run; means from 5 tau on. Statistical error of each mean about 0.3% "
            "(about 1000 samples of 300 degrees of freedom; the force precision applies to the vdW and incremental bond laws, so with total bonds and no vdW mixed equals double).\n\n")
    f.write("| safety | precision | dt [fs] | T_trans [K] | T_rot [K] | E_bond / 3kT per bond | element-steps/s | simulated ps per wall s |\n")
    f.write("| --- | --- | --- | --- | --- | --- | --- | --- |\n")
    for r in rows:
        f.write(f"| {r['safety']} | {r['precision']} | {r['dt_fs']:.3f} | {r['T_trans_K']:.1f} | {r['T_rot_K']:.1f} | "
                f"{r['bond_energy_per_bond_over_3kT']:.4f} | {r['element_steps_per_s']:.3g} | {r['simulated_ps_per_wall_s']:.3g} |\n")
print(open(f"{out}/thermal_accuracy_cpu.md").read())
PY
