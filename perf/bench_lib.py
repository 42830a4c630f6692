"""Shared helpers of the perf/ benchmarks: run the cntdem binary on a scene
with overrides, one process per (backend, threads), and read its run record.

Every benchmark runs the same binary for every backend in one invocation, so
numbers in one table are measured side by side on one machine."""
import json
import os
import platform
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def binary():
    b = os.environ.get("CNTDEM_BIN") or os.path.join(os.environ.get("BUILD_DIR", os.path.join(ROOT, "build")), "cntdem")
    if not os.access(b, os.X_OK):
        sys.exit(f"benchmark: no cntdem binary at {b} (build it, or set CNTDEM_BIN)")
    return b


def backends(bin_path):
    out = subprocess.run([bin_path, "backends"], capture_output=True, text=True, check=True).stdout
    # one line per backend: "name   (hardware)"; a cuda line whose GPU is
    # missing says so in the parentheses and is left out
    names = []
    for line in out.splitlines():
        if not line.strip():
            continue
        name = line.split()[0]
        if name == "cuda" and ("no usable" in line or "compute capability" not in line):
            continue
        names.append(name)
    return names


def cpu_name():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def gpu_name():
    try:
        r = subprocess.run(["nvidia-smi", "--query-gpu=name,memory.total", "--format=csv,noheader"],
                           capture_output=True, text=True, timeout=30)
        return r.stdout.strip().splitlines()[0] if r.returncode == 0 and r.stdout.strip() else None
    except (OSError, subprocess.TimeoutExpired):
        return None


# Overrides that turn off everything but the physics: a benchmark times the
# step loop, not the file system.
QUIET_OUTPUT = ["output.h5md=false", "output.lammps_dump=false", "output.plots=false", "output.checkpoint=false"]


def run(bin_path, scene, out_dir, backend, threads=None, overrides=(), timeout=3600, profile=True):
    """Runs one scene; returns its run record (dict) plus 'process_wall_s'.
    profile: per-kernel times in the record (each kernel group fenced), which
    the benchmark tables' kernel shares need; element_steps_per_s is the step
    loop's either way."""
    os.makedirs(out_dir, exist_ok=True)
    cmd = [bin_path, "run"] + ([scene] if scene else []) + ["--backend", backend, "--out", out_dir, "--quiet", "--no-plots", "--overwrite"]
    if profile:
        cmd.append("--profile")
    if threads:
        cmd += ["--threads", str(threads)]
    for o in overrides:
        cmd += ["--set", o]
    env = dict(os.environ)
    env.setdefault("OMP_PROC_BIND", "spread")
    env.setdefault("OMP_PLACES", "threads")
    t0 = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    wall = time.time() - t0
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stderr[-2000:]}")
    rec = json.load(open(os.path.join(out_dir, "run.json")))
    rec["process_wall_s"] = wall
    rec["command"] = " ".join(cmd)
    return rec


def kernel_shares(rec, top=6):
    ks = sorted(rec.get("kernels", {}).items(), key=lambda kv: -kv[1]["seconds"])
    return ", ".join(f"{k} {v['share']:.0%}" for k, v in ks[:top])


def git_hash(rec):
    return rec.get("program", {}).get("git_hash", "?")


def save_plot(plot, path, *args):
    """Draws a benchmark's PNG; without matplotlib (a GPU machine may lack it)
    says so and leaves the JSON for `perf/replot.py` to draw later."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print(f"[bench] matplotlib missing: {path} not drawn (run perf/replot.py on the JSON)", file=sys.stderr)
        return
    plot(path, *args)
