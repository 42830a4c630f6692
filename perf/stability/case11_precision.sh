#!/usr/bin/env bash
# Stability case 11: [precision] forces = "mixed" against "double".
#   (a) energy drift of the long undamped bent tube (case 2's scene, 10^6 steps at 9 fs);
#   (b) energy fluctuation against dt (where float noise takes over from the integrator);
#   (c) which configs/ scenes mixed precision refuses, and the float floor behind it;
#   (d) the paper ring (configs/ring.toml) in both precisions: final overlap, radius, time.
# Writes perf/results/stability/case11_precision.md (report), case11_precision_data.json (the
# numbers) and the verdict case11_precision.json (or $CNTDEM_RESULT, as perf/stability/run.sh sets).
# usage: perf/stability/case11_precision.sh [--quick] [serial|openmp|cuda]   (default serial)
#   --quick: 100x shorter runs and a 10x shorter ring (a smoke test)
#   CNTDEM_SKIP_BUILD=1 uses the binaries already in the build folder; BUILD_DIR picks it.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
quick="" backend=serial
for a in "$@"; do
  if [ "$a" = "--quick" ]; then quick="--quick"; else backend=$a; fi
done
[ -n "${CNTDEM_SKIP_BUILD:-}" ] || bash "$root/scripts/build.sh" cntdem precision_case >&2
build=${BUILD_DIR:-$root/build}
outdir=$root/perf/results/stability
mkdir -p "$outdir"
name=case11_precision${quick:+_quick}
md=$outdir/$name.md json=$outdir/${name}_data.json verdict=${CNTDEM_RESULT:-$outdir/$name.json}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export OMP_PROC_BIND=false OMP_WAIT_POLICY=passive

"$build/perf/precision_case" --backend "$backend" $quick --json "$tmp/energy.json" > "$tmp/energy.md"
"$build/perf/precision_case" --refusals "$root/configs" --json "$tmp/refusals.json" > "$tmp/refusals.md"

# (d) the ring, both precisions, same backend and threads (OpenMP on all cores when asked)
ring_args=(--backend "$backend" --quiet --no-plots --set output.h5md=false --set output.lammps_dump=false)
if [ -n "$quick" ]; then
  ring_args+=(--set 'stage[0].steps=2000' --set 'stage[1].steps=25000' --set 'stage[2].steps=3000')
fi
for p in double mixed; do
  "$build/cntdem" run "$root/configs/ring.toml" "${ring_args[@]}" --set "precision.forces=\"$p\"" \
    --out "$tmp/ring_$p" > "$tmp/ring_$p.log" 2>&1 || echo "ring ($p) failed: $(tail -2 "$tmp/ring_$p.log")" >&2
done

/usr/bin/python3 - "$tmp" "$md" "$json" "$backend" "$quick" "$verdict" <<'EOF'
import json, os, subprocess, sys, platform
tmp, md, js, backend, quick, verdict_path = sys.argv[1:7]
root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(md))))
def sh(cmd):
    try:
        return subprocess.check_output(cmd, shell=True, text=True, cwd=root).strip()
    except Exception:
        return "unknown"
cpu = sh("grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'")
git = sh("git rev-parse --short HEAD") + ("" if sh("git diff --quiet && echo clean") == "clean" else "-dirty")
def load(f):  # C's printf writes a stopped run's NaN as nan / -nan
    return json.loads(open(os.path.join(tmp, f)).read().replace("-nan", "NaN").replace("nan", "NaN"))
rows = load("energy.json") + load("refusals.json")
ring = {}
for p in ("double", "mixed"):
    f = os.path.join(tmp, f"ring_{p}", "run.json")
    if os.path.exists(f):
        r = json.load(open(f))
        a = r.get("analysis", {})
        ring[p] = {"status": r.get("status"), "wall_time_s": r.get("wall_time_s"), "steps": r.get("steps"),
                   "element_steps_per_s": r.get("element_steps_per_s"), "threads": r.get("threads"),
                   "analysis": a, "kernels": r.get("kernels")}
        rows.append({"part": "ring", "forces": p, **{k: v for k, v in ring[p].items() if k != "kernels"}})
def ring_value(a, *keys):
    for k in keys:
        if k in a:
            return a[k]
    return None
with open(md, "w") as out:
    out.write("# Stability case 11: mixed precision\n\n")
    out.write(f"Machine: {cpu}, {os.cpu_count()} cores, shared with other jobs (timings are single measurements "
              f"on a loaded machine); {platform.system()} {platform.release()}.\n")
    out.write(f"Git: {git}; backend: {backend}. Command: `perf/stability/case11_precision.sh {quick} {backend}` "
              "(program: perf/stability/precision_case.cpp, measurement: tests/stability_cases.hpp).\n\n")
    out.write("`mixed` evaluates the force laws in float from relative kinematics formed in double; state and "
              "sums stay double (docs/scene_reference.md, *Precision*).\n\n")
    out.write(open(os.path.join(tmp, "energy.md")).read())
    out.write(open(os.path.join(tmp, "refusals.md")).read())
    out.write("### (d) The paper ring\n\nconfigs/ring.toml" + (" (quick: stages cut to 2000/25000/3000 steps)" if quick else "") +
              f", both precisions, backend {backend}, outputs off.\n\n")
    out.write("| forces | status | steps | wall (s) | element-steps/s | final ring analysis |\n|---|---|---|---|---|---|\n")
    for p, r in ring.items():
        a = r["analysis"] or {}
        summary = ", ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}" for k, v in a.items()
                            if isinstance(v, (int, float, str)) and not isinstance(v, bool))
        out.write(f"| {p} | {r['status']} | {r['steps']} | {r['wall_time_s']:.1f} | {r['element_steps_per_s']:.3g} | {summary} |\n")
    if "double" in ring and "mixed" in ring:
        sd, sm = ring["double"]["element_steps_per_s"], ring["mixed"]["element_steps_per_s"]
        out.write(f"\nSpeed, mixed / double: {sm / sd:.3f} (one run each, loaded machine).\n")
        kd = {k: v.get("seconds") for k, v in (ring["double"].get("kernels") or {}).items() if isinstance(v, dict)}
        km = {k: v.get("seconds") for k, v in (ring["mixed"].get("kernels") or {}).items() if isinstance(v, dict)}
        force = [k for k in kd if k.startswith("bonds::parallel_bond") or k.startswith("vdw::nearest_choose")]
        if force:
            out.write("Force-law kernels (s, double -> mixed): " +
                      ", ".join(f"{k} {kd[k]:.2f} -> {km.get(k, float('nan')):.2f}" for k in force) + ".\n")
    out.write("\n")
json.dump({"machine": cpu, "git": git, "backend": backend, "quick": bool(quick), "rows": rows}, open(js, "w"), indent=1)
# the verdict: every run finished with a finite energy, the refusal table was made, both rings ran
longs = [r for r in rows if r.get("part") == "long"]
finite = all(r["fluctuation"] == r["fluctuation"] for r in longs if r["bonds"] == "total") and len(longs) == 4
refused = [r["scene"] for r in rows if r.get("part") == "refusal" and r["refused"]]
rings_ok = all(ring.get(p, {}).get("status") == "completed" for p in ("double", "mixed"))
def pick(f, p):
    return next(r for r in longs if r["bonds"] == f and r["forces"] == p)
summary = "; ".join(f"{f}: drift/fluctuation {pick(f, 'double')['drift'] / pick(f, 'double')['fluctuation']:.2g} (double) "
                    f"vs {pick(f, 'mixed')['drift'] / pick(f, 'mixed')['fluctuation']:.2g} (mixed)" for f in ("total", "incremental")) if finite else "incomplete"
result = (f"Result on {backend}: 10^6-step bent tube {summary}; mixed refused for {', '.join(refused) or 'none'}; "
          f"ring both precisions {'completed' if rings_ok else 'NOT completed'}")
with open(md, "a") as out:
    out.write(result + "\n")
json.dump({"case": "11", "title": "Case 11: mixed precision", "command": "perf/stability/case11_precision.sh",
           "criterion": "single/mixed drift over a long run measured and documented; refused where meaningless",
           "result": result, "pass": bool(finite and rings_ok), "report": md}, open(verdict_path, "w"), indent=2)
print(f"wrote {md}", file=sys.stderr)
EOF
