#!/usr/bin/env bash
# Stability case 10, long version: the paper's ring, checkpointed in the
# middle of the slide stage (step 150000), restarted on OpenMP and on the
# Serial backend; both continuations must end bit for bit where the straight
# run ends (final energies, residual forces and the ring analysis). ~3 min.
set -euo pipefail
threads=${CNTDEM_THREADS:-$(nproc)}
out=$CNTDEM_STABILITY_OUT
export OMP_PROC_BIND=spread OMP_PLACES=threads
"$CNTDEM_BIN" run --threads "$threads" --out "$out/straight" --checkpoint-every 150000 --quiet --no-plots --overwrite
"$CNTDEM_BIN" run --restart "$out/straight/checkpoint.h5" --threads "$threads" --out "$out/restart_openmp" --quiet --no-plots --overwrite
"$CNTDEM_BIN" run --restart "$out/straight/checkpoint.h5" --backend serial --out "$out/restart_serial" --quiet --no-plots --overwrite
/usr/bin/python3 - "$out" "$CNTDEM_RESULT" <<'PY'
import json, sys
import h5py, numpy as np
out, result = sys.argv[1], sys.argv[2]
s, o, r = (json.load(open(f"{out}/{d}/run.json")) for d in ("straight", "restart_openmp", "restart_serial"))
FIELDS = ("position", "velocity", "orientation", "angular_velocity", "force")
def last_frame(d):
    with h5py.File(f"{out}/{d}/trajectory.h5", "r") as f:
        g = f["particles/tubes"]
        step = int(g["position/step"][-1])
        return step, {k: np.array(g[f"{k}/value"][-1]) for k in FIELDS}
def same_state(a, b):
    return a[0] == b[0] and all(np.array_equal(a[1][k], b[1][k]) for k in FIELDS)
st, so, sr = last_frame("straight"), last_frame("restart_openmp"), last_frame("restart_serial")
# OpenMP continuation: the same backend and threads, so everything is bitwise,
# the run's reductions (energies, residuals) included
same_o = s["final"] == o["final"] and s["analysis"] == o["analysis"] and same_state(st, so)
# Serial continuation of the OpenMP run: the state is bitwise (fixed-order
# gathers, no atomics); the energies are parallel reductions whose summation
# order follows the thread count, so they agree to rounding only
def rel(a, b):
    return abs(a - b) / max(abs(a), abs(b), 1e-300)
e_keys = [k for k in s["final"] if k.endswith("_eV") or k.endswith("_eV_per_A")]
worst = max(rel(s["final"][k], r["final"][k]) for k in e_keys)
state_s = same_state(st, sr) and s["analysis"] == r["analysis"]
same_s = state_s and worst <= 1e-13
ck = o["restarted_from"]["step"]
res = (f"restart at step {ck} of {s['steps']}: OpenMP continuation {'bitwise identical' if same_o else 'DIFFERENT'} "
       f"(state, energies, ring analysis); Serial continuation: state (positions, velocities, orientations, spins, "
       f"forces at step {sr[0]}) {'bitwise identical' if state_s else 'DIFFERENT'}, ring analysis "
       f"{'identical' if s['analysis'] == r['analysis'] else 'DIFFERENT'}, energies within {worst:.1e} relative "
       f"(reduction order; bound 1e-13) (E_total {s['final']['total_energy_eV']:.10g} eV, radius {s['analysis']['radius_nm']:.6g} nm)")
json.dump({"case": "10", "title": "restart of the paper ring (long)",
           "criterion": "straight run == checkpoint at step 150000 + restart: on OpenMP bitwise (state, energies, ring analysis); "
                        "continued on Serial, the state bitwise and the energies (parallel reductions) within 1e-13 relative",
           "result": res, "pass": bool(same_o and same_s), "command": "perf/stability/run.sh 'case10*'",
           "details": {"straight": s["final"], "restart_openmp": o["final"], "restart_serial": r["final"],
                       "serial_energy_max_rel_diff": worst}},
          open(result, "w"), indent=2)
print(res)
PY
