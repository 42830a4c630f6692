#!/usr/bin/env bash
# Stability case 12: the paper's ring (configs/ring.toml) run 10x longer than
# it needs: 3.0e6 steps instead of 3.0e5 (bend 2e4 as before: it is a
# kinematic drive; slide 2.5e6 instead of 2.5e5, settle 4.8e5 instead of
# 3e4; 32 ns), stays a stable ring. Runs the 1x protocol beside it for
# comparison. About 9 min on 2 idle cores of the development machine.
# Run through perf/stability/run.sh (sets CNTDEM_BIN, CNTDEM_RESULT, ...).
set -euo pipefail
threads=${CNTDEM_THREADS:-$(nproc)}
out=$CNTDEM_STABILITY_OUT
scene=$out/ring_10x.toml
sed -e 's/^name = "paper-ring"/name = "paper-ring-10x"/' -e 's/^steps = 250000$/steps = 2500000/' \
    -e 's/^steps = 30000$/steps = 480000/' "$CNTDEM_ROOT/configs/ring.toml" > "$scene"
grep -q '^steps = 2500000$' "$scene" && grep -q '^steps = 480000$' "$scene" || { echo "ring.toml changed: edit the sed lines"; exit 2; }
export OMP_PROC_BIND=spread OMP_PLACES=threads
"$CNTDEM_BIN" run --threads "$threads" --out "$out/ring_1x" --quiet --no-plots --overwrite || true
"$CNTDEM_BIN" run "$scene" --threads "$threads" --out "$out/ring_10x" --quiet --no-plots --overwrite || true
/usr/bin/python3 - "$out" "$CNTDEM_RESULT" "$threads" <<'PY'
import json, sys
out, result, threads = sys.argv[1], sys.argv[2], sys.argv[3]
def load(d):
    try:
        return json.load(open(f"{out}/{d}/run.json"))
    except Exception as e:
        return {"status": f"no run record: {e}"}
one, ten = load("ring_1x"), load("ring_10x")
def thermo(d):
    rows = []
    for line in open(f"{out}/{d}/thermo.log"):
        if line.startswith("#"): continue
        v = line.split(); rows.append((int(v[0]), float(v[6])))  # step, E_total
    return rows
checks, details = [], {"threads": int(threads), "runs": {}}
ok = one.get("status") == "completed" and ten.get("status") == "completed"
checks.append(("both runs complete (no NaN, no guard)", ok, f"1x: {one.get('status')}, 10x: {ten.get('status')}"))
if ok:
    a1, a10 = one["analysis"], ten["analysis"]
    for k, r in (("1x", one), ("10x", ten)):
        details["runs"][k] = {"steps": r["steps"], "simulated_time_ps": r["simulated_time_ps"], "wall_time_s": r["wall_time_s"],
                              "analysis": r["analysis"], "final": r["final"]}
    checks.append(("closed ring", a10["closed"], f"closed = {a10['closed']}"))
    checks.append(("ends in vdW contact (>= half the 1x contact)", a10["contact_elements"] >= 0.5 * a1["contact_elements"],
                   f"{a10['contact_elements']} elements in contact (1x: {a1['contact_elements']})"))
    checks.append(("largest local curvature < 0.2 1/nm (paper)", a10["max_local_curvature_per_nm"] < 0.2,
                   f"{a10['max_local_curvature_per_nm']:.4f} 1/nm"))
    dr = a10["radius_nm"] / a1["radius_nm"] - 1
    checks.append(("radius within 10% of the 1x run", abs(dr) < 0.10, f"{a10['radius_nm']:.2f} nm vs {a1['radius_nm']:.2f} nm ({dr:+.1%})"))
    e1, e10 = one["final"]["total_energy_eV"], ten["final"]["total_energy_eV"]
    checks.append(("no energy gained: E_total(10x) <= E_total(1x) + 0.5 eV", e10 <= e1 + 0.5, f"{e10:.2f} eV vs {e1:.2f} eV"))
    # after the kinematic bend the system is only damped: E_total may not rise
    rows = [r for r in thermo("ring_10x") if r[0] >= 20000]
    rise, low = 0.0, float("inf")
    for _, e in rows:
        low = min(low, e); rise = max(rise, e - low)
    checks.append(("largest rise of E_total after the bend < 1 eV", rise < 1.0, f"{rise:.3g} eV"))
    checks.append(("at rest: E_kin < 0.01 eV", ten["final"]["kinetic_energy_eV"] < 0.01, f"{ten['final']['kinetic_energy_eV']:.3g} eV"))
passed = all(c[1] for c in checks)
details["checks"] = [{"criterion": c, "pass": p, "value": v} for c, p, v in checks]
summary = "; ".join(v for c, p, v in checks[1:]) if ok else checks[0][2]
json.dump({"case": "12", "title": "long run: ring 10x longer than needed",
           "criterion": "after 10x the steps (3.0e6; slide and settle stretched): closed ring in vdW contact, max curvature < 0.2 1/nm, "
                        "radius within 10% of the 1x run, no energy gained, at rest, no NaN",
           "result": summary, "pass": passed, "command": "perf/stability/run.sh 'case12*'", "details": details},
          open(result, "w"), indent=2)
PY
