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
out, result = sys.argv[1], sys.argv[2]
s, o, r = (json.load(open(f"{out}/{d}/run.json")) for d in ("straight", "restart_openmp", "restart_serial"))
same_o = s["final"] == o["final"] and s["analysis"] == o["analysis"]
same_s = s["final"] == r["final"] and s["analysis"] == r["analysis"]
ck = o["restarted_from"]["step"]
res = (f"restart at step {ck} of {s['steps']}: OpenMP continuation {'identical' if same_o else 'DIFFERENT'}, "
       f"Serial continuation {'identical' if same_s else 'DIFFERENT'} (E_total {s['final']['total_energy_eV']:.10g} eV, "
       f"radius {s['analysis']['radius_nm']:.6g} nm)")
json.dump({"case": "10", "title": "restart of the paper ring (long)",
           "criterion": "straight run == checkpoint at step 150000 + restart, bitwise (final energies, forces, ring analysis), "
                        "on OpenMP and on Serial",
           "result": res, "pass": same_o and same_s, "command": "perf/stability/run.sh 'case10*'",
           "details": {"straight": s["final"], "restart_openmp": o["final"], "restart_serial": r["final"]}},
          open(result, "w"), indent=2)
PY
