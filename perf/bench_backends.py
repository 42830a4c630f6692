#!/usr/bin/env python3
"""Backend comparison: the same scenes on Serial, OpenMP (every thread count of
this machine) and CUDA (when compiled in and a GPU is present), in one run.

Each scene runs under every model preset of --presets (default: paper and
recommended, the one a scene file gets without a [model] table), so what a
user pays by default is on record beside the paper's model.

Writes <out>/backends.{json,md,png}: element-steps/s, speed-up over Serial,
parallel efficiency, per-kernel time shares, the parity of the energies
against Serial after the same steps, (CUDA) achieved bandwidth against the
card's measured copy bandwidth, and the cost of each preset against the
paper's, per step and per simulated picosecond (the presets' time steps differ).

Usage: perf/bench_backends.sh [--quick] [--film N] [--bundle N] [--steps K] [--no-ring]
                              [--threads T | --thread-list 1,2,4] [--backends serial,openmp,cuda]
                              [--presets paper,recommended] [--out DIR]"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_lib as bl  # noqa: E402
import bytes_model  # noqa: E402


def configs(available, thread_counts):
    cfg = []
    if "serial" in available:
        cfg.append(("serial", None))
    if "openmp" in available:
        cfg += [("openmp", t) for t in thread_counts]
    if "cuda" in available:
        cfg.append(("cuda", None))
    return cfg


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--film", type=int, default=100000, help="film elements (default 1e5)")
    ap.add_argument("--bundle", type=int, default=20000, help="bundle elements (0 = skip)")
    ap.add_argument("--steps", type=int, default=200, help="steps per film/bundle run")
    ap.add_argument("--no-ring", action="store_true", help="skip the full ring protocol")
    ap.add_argument("--quick", action="store_true", help="tiny sizes, for smoke tests")
    ap.add_argument("--threads", type=int, default=os.cpu_count(), help="most OpenMP threads (default: every core)")
    ap.add_argument("--thread-list", default="", help="OpenMP thread counts, comma list (default: 1 to --threads, each)")
    ap.add_argument("--backends", default="", help="comma list to restrict (default: all compiled in)")
    ap.add_argument("--presets", default="paper,recommended", help="model presets, comma list (default: both)")
    ap.add_argument("--copy-bandwidth", type=float, default=0, help="GB/s; default: `cntdem bandwidth` on CUDA")
    ap.add_argument("--out", default=os.path.join(bl.ROOT, "perf", "results"))
    a = ap.parse_args()
    if a.quick:
        # a bundle of 10^3 is too narrow for the multi rule's reach (the box must exceed twice it)
        a.film, a.bundle, a.steps, a.no_ring = 2000, 2000, 20, True

    thread_counts = [int(t) for t in a.thread_list.split(",")] if a.thread_list else list(range(1, a.threads + 1))
    a.threads = max(thread_counts)
    binp = bl.binary()
    avail = bl.backends(binp)
    if a.backends:
        avail = [b for b in avail if b in a.backends.split(",")]
    work = os.path.join(bl.ROOT, "out", "bench_backends")
    scenes = [("film", os.path.join(bl.ROOT, "configs", "film.toml"),
               [f"generator.elements={a.film}", f"stage[0].steps={a.steps}"])]
    if a.bundle:
        scenes.append(("bundle", os.path.join(bl.ROOT, "configs", "bundle.toml"),
                       [f"generator.elements={a.bundle}", f"stage[0].steps={a.steps}"]))
    if not a.no_ring:
        scenes.append(("ring", None, []))

    copy_bw = a.copy_bandwidth or (measure_copy_bandwidth(binp) if "cuda" in avail else 0)
    rows = []
    presets = [p for p in a.presets.split(",") if p]
    for (name, path, scene_ov), preset in [(sc, p) for sc in scenes for p in presets]:
        ov = scene_ov + [f"model.preset={preset}"]
        serial_rec = None
        omp1 = None
        for backend, threads in configs(avail, thread_counts):
            # the ring is a long protocol: on OpenMP only 1 thread and all threads
            if name == "ring" and backend == "openmp" and threads not in (1, a.threads):
                continue
            tag = f"{name}-{preset}-{backend}{threads or ''}"
            print(f"[bench] {tag} ...", file=sys.stderr, flush=True)
            try:
                rec = bl.run(binp, path, os.path.join(work, tag), backend, threads, ov + bl.QUIET_OUTPUT)
            except Exception as e:  # a backend that fails is reported, not hidden
                rows.append({"scene": name, "preset": preset, "backend": backend, "threads": threads,
                             "error": str(e)[-400:]})
                continue
            if backend == "serial":
                serial_rec = rec
            if backend == "openmp" and threads == 1:
                omp1 = rec
            row = {
                "scene": name, "preset": preset, "backend": backend, "threads": rec.get("threads"),
                "device": rec.get("device"), "elements": rec["elements"], "steps": rec["steps"],
                "dt_ps": rec["dt_ps"], "wall_time_s": rec["wall_time_s"],
                "kernel_time_s": rec["kernel_time_s"], "element_steps_per_s": rec["element_steps_per_s"],
                "kernel_share": {k: v["share"] for k, v in rec.get("kernels", {}).items()},
                "final": rec.get("final", {}), "git_hash": bl.git_hash(rec), "command": rec["command"],
            }
            if serial_rec:
                row["speedup_vs_serial"] = rec["element_steps_per_s"] / serial_rec["element_steps_per_s"]
                e0 = serial_rec["final"].get("total_energy_eV", 0.0)
                e1 = rec["final"].get("total_energy_eV", 0.0)
                row["parity_rel_energy_vs_serial"] = abs(e1 - e0) / max(abs(e0), 1e-300)
            if backend == "openmp" and omp1:
                row["efficiency_vs_1_thread"] = rec["element_steps_per_s"] / omp1["element_steps_per_s"] / threads
                row["element_steps_per_s_per_core"] = rec["element_steps_per_s"] / threads
            if backend == "cuda" and copy_bw:
                row["bandwidth"] = bytes_model.bandwidth_table(rec, copy_bw)
            rows.append(row)

    add_preset_ratios(rows)
    os.makedirs(a.out, exist_ok=True)
    meta = {"cpu": bl.cpu_name(), "gpu": bl.gpu_name(), "cores": os.cpu_count(),
            "copy_bandwidth_GBps": copy_bw or None, "quick": a.quick}
    stem = os.path.join(a.out, "backends" + ("_quick" if a.quick else ""))
    json.dump({"machine": meta, "rows": rows}, open(stem + ".json", "w"), indent=2)
    write_markdown(stem + ".md", meta, rows, a)
    bl.save_plot(plot, stem + ".png", rows)
    print(open(stem + ".md").read())


def add_preset_ratios(rows):
    """Each preset's cost against the paper model's on the same scene, backend and threads:
    per step (time per step / paper's) and per simulated ps (the time steps differ)."""
    base = {(r["scene"], r["backend"], r["threads"]): r for r in rows
            if r.get("preset") == "paper" and "error" not in r}
    for r in rows:
        b = base.get((r["scene"], r["backend"], r["threads"]))
        if "error" in r or not b:
            continue
        per_step = b["element_steps_per_s"] / r["element_steps_per_s"] * r["elements"] / b["elements"]
        r["step_cost_vs_paper"] = per_step
        r["simulated_time_cost_vs_paper"] = per_step * b["dt_ps"] / r["dt_ps"]


def measure_copy_bandwidth(binp):
    """Device-to-device copy bandwidth of the card (bytes read + written per
    second, median of the faster of deep_copy and a copy kernel)."""
    import subprocess
    import tempfile
    path = os.path.join(tempfile.mkdtemp(), "bandwidth.json")
    r = subprocess.run([binp, "bandwidth", "--backend", "cuda", "--mib", "2048", "--reps", "30", "--out", path],
                       capture_output=True, text=True)
    try:
        m = json.load(open(path))["methods"]
        return max(v["GB_per_s_median"] for v in m.values())
    except (OSError, ValueError, KeyError):
        print(f"[bench] no copy bandwidth measured: {r.stderr.strip()[:200]}", file=sys.stderr)
        return 0


def write_markdown(path, meta, rows, a):
    with open(path, "w") as f:
        f.write("# Backend comparison\n\n")
        f.write(f"Machine: {meta['cpu']}, {meta['cores']} cores" + (f"; GPU {meta['gpu']}" if meta["gpu"] else "") + "\n")
        f.write(f"Command: `perf/bench_backends.sh {' '.join(sys.argv[1:])}`; git {rows[0].get('git_hash', '?') if rows else '?'}\n\n")
        f.write("| scene | preset | N | backend | threads | wall (s) | element-steps/s | per core | speed-up vs serial | efficiency | parity ΔE/E vs serial | top kernels |\n")
        f.write("|---|---|---|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            if "error" in r:
                f.write(f"| {r['scene']} | {r.get('preset', '')} | | {r['backend']} | {r['threads'] or ''} | failed: {r['error'][:80]} |||||||\n")
                continue
            sh = ", ".join(f"{k} {v:.0%}" for k, v in sorted(r["kernel_share"].items(), key=lambda kv: -kv[1])[:3])
            f.write(f"| {r['scene']} | {r['preset']} | {r['elements']} | {r['backend']} | {r['threads'] if r['backend'] == 'openmp' else ''} | "
                    f"{r['wall_time_s']:.1f} | {r['element_steps_per_s']:.3e} | "
                    f"{r.get('element_steps_per_s_per_core', float('nan')):.3e} | {r.get('speedup_vs_serial', float('nan')):.2f} | "
                    f"{r.get('efficiency_vs_1_thread', float('nan')):.0%} | {r.get('parity_rel_energy_vs_serial', float('nan')):.1e} | {sh} |\n")
        ratios = [r for r in rows if "step_cost_vs_paper" in r and r["preset"] != "paper"]
        if ratios:
            f.write("\n## Each preset's cost against the paper model's (same scene, backend and threads)\n\n")
            f.write("| scene | preset | backend | threads | dt (fs) | dt paper (fs) | cost per step | cost per simulated ps |\n|---|---|---|---|---|---|---|---|\n")
            paper_dt = {(r["scene"], r["backend"], r["threads"]): r["dt_ps"] for r in rows
                        if r.get("preset") == "paper" and "error" not in r}
            for r in ratios:
                f.write(f"| {r['scene']} | {r['preset']} | {r['backend']} | {r['threads'] if r['backend'] == 'openmp' else ''} | "
                        f"{r['dt_ps'] * 1e3:.2f} | {paper_dt[(r['scene'], r['backend'], r['threads'])] * 1e3:.2f} | "
                        f"{r['step_cost_vs_paper']:.2f}x | {r['simulated_time_cost_vs_paper']:.2f}x |\n")
        bw = [r for r in rows if "bandwidth" in r]
        if bw:
            f.write(f"\n## GPU memory traffic (copy bandwidth measured on the card: {meta['copy_bandwidth_GBps']:.0f} GB/s)\n\n")
            f.write("| scene | N | kernel | bytes/element-step | achieved GB/s | fraction of copy |\n|---|---|---|---|---|---|\n")
            for r in bw:
                for k in r["bandwidth"]["kernels"]:
                    f.write(f"| {r['scene']} ({r['preset']}) | {r['elements']} | {k['kernel']} | {k['bytes_per_element_step']:.0f} | "
                            f"{k['achieved_GBps']:.0f} | {k['fraction_of_copy']:.0%} |\n")
                t = r["bandwidth"]["total"]
                f.write(f"| {r['scene']} ({r['preset']}) | {r['elements']} | **all modelled** | {t['bytes_per_element_step']:.0f} | "
                        f"{t['achieved_GBps']:.0f} | {t['fraction_of_copy']:.0%} (of floor: {t['fraction_of_floor']:.0%}) |\n")
                if r["bandwidth"]["not_modelled"]:
                    f.write(f"\nNot modelled ({r['scene']}): {', '.join(r['bandwidth']['not_modelled'])}\n\n")


def plot(path, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if not any("error" not in r for r in rows):
        print(f"[bench] no successful run: {path} not drawn", file=sys.stderr)
        return
    ok = [r for r in rows if "error" not in r]
    scenes = list(dict.fromkeys(r["scene"] for r in ok))
    fig, axes = plt.subplots(1, len(scenes), figsize=(4.5 * len(scenes), 4), squeeze=False)
    for ax, sc in zip(axes[0], scenes):
        rs = [r for r in ok if r["scene"] == sc]
        labels = [r["backend"] + (f"\n{r['threads']}t" if r["backend"] == "openmp" else "") + f"\n{r.get('preset', 'paper')[:5]}"
                  for r in rs]
        vals = [r["element_steps_per_s"] for r in rs]
        bars = ax.bar(range(len(rs)), vals, color=["#777" if r["backend"] == "serial" else "#3a7" if r["backend"] == "openmp" else "#c44" for r in rs])
        for bar, r in zip(bars, rs):
            sp = r.get("speedup_vs_serial")
            if sp:
                ax.annotate(f"{sp:.1f}x", (bar.get_x() + bar.get_width() / 2, bar.get_height()), ha="center", va="bottom", fontsize=8)
        ax.set_xticks(range(len(rs)))
        ax.set_xticklabels(labels, fontsize=8)
        ax.set_yscale("log")
        ax.set_title(f"{sc} (N = {rs[0]['elements']})")
        ax.set_ylabel("element-steps / s")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
