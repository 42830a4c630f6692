#!/usr/bin/env bash
# Benchmark: the paper's ring scene on the OpenMP backend with 1..nproc
# threads, side by side in one run. Writes perf/results/ring_threads.{json,md}.
# Usage: perf/ring_threads.sh [max_threads]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/build.sh" cntdem >&2
bin=${BUILD_DIR:-$root/build}/cntdem
max=${1:-$(nproc)}
out=$root/perf/results
mkdir -p "$out"
export OMP_PROC_BIND=spread OMP_PLACES=threads
runs=()
for t in $(seq 1 "$max"); do
  dir=$root/out/perf-ring-${t}t
  "$bin" run --threads "$t" --out "$dir" --quiet --no-plots --overwrite
  runs+=("$dir/run.json")
done
/usr/bin/python3 - "$out" "${runs[@]}" <<'PY'
import json, sys, platform
out, files = sys.argv[1], sys.argv[2:]
recs = [json.load(open(f)) for f in files]
base = recs[0]["element_steps_per_s"]
rows = []
for r in recs:
    rows.append({
        "backend": r["backend"], "threads": r["threads"], "device": r["device"],
        "elements": r["elements"], "steps": r["steps"], "wall_time_s": r["wall_time_s"],
        "element_steps_per_s": r["element_steps_per_s"],
        "speedup_vs_1_thread": r["element_steps_per_s"] / base,
        "parallel_efficiency": r["element_steps_per_s"] / base / r["threads"],
        "git_hash": r["program"]["git_hash"],
        "kernel_share": {k: round(v["share"], 4) for k, v in r["kernels"].items()},
        "ring": r.get("analysis", {}),
    })
json.dump(rows, open(f"{out}/ring_threads.json", "w"), indent=2)
with open(f"{out}/ring_threads.md", "w") as f:
    f.write(f"# Paper ring (1000 elements, {rows[0]['steps']} steps), OpenMP backend\n\n")
    f.write(f"Machine: {rows[0]['device']}, {platform.node()}; git {rows[0]['git_hash']}; command: perf/ring_threads.sh\n\n")
    f.write("| threads | wall time (s) | element-steps/s | speed-up | efficiency |\n|---|---|---|---|---|\n")
    for r in rows:
        f.write(f"| {r['threads']} | {r['wall_time_s']:.1f} | {r['element_steps_per_s']:.3e} | "
                f"{r['speedup_vs_1_thread']:.2f} | {r['parallel_efficiency']:.0%} |\n")
    f.write("\nKernel time shares (last row): " +
            ", ".join(f"{k} {v:.0%}" for k, v in sorted(rows[-1]["kernel_share"].items(), key=lambda kv: -kv[1])) + "\n")
print(open(f"{out}/ring_threads.md").read())
PY
