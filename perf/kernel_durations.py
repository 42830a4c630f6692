#!/usr/bin/env python3
"""What a small system's GPU step is made of: each kernel's time on the card, read by Nsight
Compute (ncu, metric gpu__time_duration) over a window of steady-state steps, against the step's
wall time in a run without the profiler. The difference is what the launches, the gaps between
kernels and the per-step read-back cost beyond the kernels themselves.

    perf/kernel_durations.py --out DIR [--elements 1000] [--presets paper,recommended]

Needs ncu on PATH and CNTDEM_BIN (a CUDA build). Writes DIR/kernel_durations.{md,json}.
"""
import argparse
import csv
import io
import json
import os
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_lib as bl  # noqa: E402
from speed_targets import PRESET_KEYS  # noqa: E402

# Kokkos launches every kernel through one generic __global__ function; the demangled name carries
# the functor, and so the function that launched it. Readable names, first match wins.
NAMES = [("leapfrog_step", "integrate::leapfrog"), ("velocity_verlet", "integrate::velocity_verlet"),
         ("gather_bond_loads", "bonds::gather"), ("BondForces", "bonds::parallel_bond"),
         ("NearestChoose", "vdw::nearest_choose"), ("NearestGather", "vdw::nearest_gather"),
         ("VdwNearest", "vdw::nearest_energy"),
         ("VdwMulti", "vdw::multi_pairs"), ("max_displacement", "vdw::displacement_check"),
         ("NeighborList", "vdw::neighbor_build"), ("wrap_positions", "vdw::neighbor_build"),
         ("clear_forces", "clear_forces"), ("StabilityGuard", "observe::stability_guard")]


def label(name):
    for key, readable in NAMES:
        if key in name:
            return readable
    return name[:80]


def ncu_runner(binp, overrides, steps, out_dir):
    """A function (skip, count) -> [(kernel, ns)] that profiles a film run of `steps` steps."""
    cmd0 = [binp, "run", os.path.join(bl.ROOT, "configs", "film.toml"), "--backend", "cuda", "--out", out_dir,
            "--quiet", "--no-plots", "--overwrite"]
    for o in overrides + [f"stage[0].steps={steps}"]:
        cmd0 += ["--set", o]
    def run_ncu(skip, count):
        cmd = ["ncu", "--metrics", "gpu__time_duration.sum", "--csv", "--kernel-name-base", "demangled",
               "--launch-skip", str(skip), "--launch-count", str(count)] + cmd0
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        rows = []
        text = r.stdout[r.stdout.find('"ID"'):] if '"ID"' in r.stdout else ""
        for row in csv.DictReader(io.StringIO(text)):
            if row.get("Metric Name") == "gpu__time_duration.sum":
                v = float(row["Metric Value"].replace(",", ""))
                unit = row.get("Metric Unit", "nsecond")
                scale = {"nsecond": 1, "usecond": 1e3, "msecond": 1e6, "second": 1e9}.get(unit, 1)
                rows.append((label(row["Kernel Name"]), v * scale))
        if not rows:
            raise RuntimeError(f"ncu gave no rows (rc {r.returncode}): {r.stderr[-1500:]}")
        return rows
    return run_ncu, cmd0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--elements", type=int, default=1000)
    ap.add_argument("--presets", default="paper,recommended")
    ap.add_argument("--launches", type=int, default=600, help="kernels profiled, after a skip of 3000")
    a = ap.parse_args()
    if not shutil.which("ncu"):
        sys.exit("kernel_durations: ncu is not on PATH")
    binp = bl.binary()
    os.makedirs(a.out, exist_ok=True)
    result = {"gpu": bl.gpu_name(), "elements": a.elements, "presets": {}}
    for preset in a.presets.split(","):
        ov = [f"generator.elements={a.elements}", f"model.preset={preset}"] + PRESET_KEYS[preset] + bl.QUIET_OUTPUT
        timed = bl.run(binp, os.path.join(bl.ROOT, "configs", "film.toml"), os.path.join(a.out, f"timed_{preset}"),
                       "cuda", overrides=ov + ["stage[0].steps=3000"], profile=False)
        wall_step = timed["loop_time_s"] / timed["steps"]
        run_ncu, cmd = ncu_runner(binp, ov, 1000, os.path.join(a.out, f"ncu_{preset}"))
        rows = run_ncu(3000, a.launches)
        # the window's steps: the integrator runs once a step
        steps = sum(1 for n, _ in rows if n.startswith("integrate::")) or 1
        per = {}
        for n, ns in rows:
            per.setdefault(n, [0, 0.0])
            per[n][0] += 1
            per[n][1] += ns
        kernels = {n: {"launches_per_step": c / steps, "us_per_step": t / steps / 1e3} for n, (c, t) in per.items()}
        busy = sum(k["us_per_step"] for k in kernels.values())
        result["presets"][preset] = {"wall_us_per_step": wall_step * 1e6, "gpu_busy_us_per_step": busy,
                                     "launches_per_step": len(rows) / steps, "window_steps": steps,
                                     "kernels": kernels, "git_hash": bl.git_hash(timed), "command": " ".join(cmd)}
    with open(os.path.join(a.out, "kernel_durations.json"), "w") as f:
        json.dump(result, f, indent=2)
    with open(os.path.join(a.out, "kernel_durations.md"), "w") as f:
        f.write(f"# Kernel durations of a {a.elements}-element film step, GPU {result['gpu']}\n\n")
        f.write("Command: `perf/kernel_durations.py --elements %d --out DIR` (ncu gpu__time_duration over %d launches "
                "after 3000; wall time from a 3000-step run without the profiler)\n\n" % (a.elements, a.launches))
        for preset, p in result["presets"].items():
            f.write(f"## {preset} (git {p['git_hash']})\n\n")
            f.write(f"Wall {p['wall_us_per_step']:.1f} µs a step; kernels busy {p['gpu_busy_us_per_step']:.1f} µs "
                    f"({p['gpu_busy_us_per_step'] / p['wall_us_per_step']:.0%}); "
                    f"{p['launches_per_step']:.2f} launches a step over {p['window_steps']} steps.\n\n")
            f.write("| kernel | launches a step | µs a step |\n|---|---|---|\n")
            for n, k in sorted(p["kernels"].items(), key=lambda kv: -kv[1]["us_per_step"]):
                f.write(f"| {n} | {k['launches_per_step']:.2f} | {k['us_per_step']:.2f} |\n")
            f.write("\n")
    print(open(os.path.join(a.out, "kernel_durations.md")).read())


if __name__ == "__main__":
    main()
