#!/usr/bin/env python3
"""Scaling benchmark: time per step against N for each generator scene (film,
bundle, agglomerate), from 10^3 up to --max-n (10^6 on CPU, 10^7 on a GPU),
on one backend. Writes <out>/scaling_<backend>.{json,md,png}; the PNG is
log-log with the ideal-linear line through the largest run. Every size runs
under each model preset of --presets (default: paper and recommended).

Usage: perf/scaling.sh [--backend openmp|cuda|serial] [--max-n N] [--presets paper,recommended] [--quick]"""
import argparse
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_lib as bl  # noqa: E402
import bytes_model  # noqa: E402

GENERATORS = ("film", "bundle", "agglomerate")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--backend", default="")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--max-n", type=float, default=0, help="default 1e7 on cuda, 1e6 otherwise")
    ap.add_argument("--work", type=float, default=0, help="element-steps per run (default 3e7 CPU, 1e9 GPU)")
    ap.add_argument("--generators", default=",".join(GENERATORS))
    ap.add_argument("--copy-bandwidth", type=float, default=0)
    ap.add_argument("--presets", default="paper,recommended", help="model presets, comma list (default: both)")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=os.path.join(bl.ROOT, "perf", "results"))
    a = ap.parse_args()
    binp = bl.binary()
    avail = bl.backends(binp)
    backend = a.backend or ("cuda" if "cuda" in avail else "openmp" if "openmp" in avail else "serial")
    gpu = backend == "cuda"
    max_n = a.max_n or (1e7 if gpu else 1e6)
    work = a.work or (1e9 if gpu else 3e7)
    if a.quick:
        max_n, work = 1e4, 2e5
    sizes = [int(10 ** e) for e in range(3, int(round(math.log10(max_n))) + 1)]
    if a.quick:  # a bundle of 10^3 is too narrow for the multi rule's reach (the box must exceed twice it)
        sizes = [2000, 10000]
    copy_bw = a.copy_bandwidth
    if gpu and not copy_bw:
        from bench_backends import measure_copy_bandwidth
        copy_bw = measure_copy_bandwidth(binp)
    rows = []
    presets = [p for p in a.presets.split(",") if p]
    for g, preset in [(g, p) for g in a.generators.split(",") for p in presets]:
        for n in sizes:
            steps = int(max(20, min(20000, work / n)))
            tag = f"{g}-{preset}-{n}-{backend}"
            print(f"[scaling] {tag}: {steps} steps", file=sys.stderr, flush=True)
            try:
                rec = bl.run(binp, os.path.join(bl.ROOT, "configs", f"{g}.toml"), os.path.join(bl.ROOT, "out", "scaling", tag),
                             backend, a.threads or None,
                             [f"generator.elements={n}", f"stage[0].steps={steps}", f"model.preset={preset}"] + bl.QUIET_OUTPUT)
            except Exception as e:
                rows.append({"generator": g, "preset": preset, "target_n": n, "error": str(e)[-400:]})
                print(f"[scaling] {tag} failed: {str(e)[-300:]}", file=sys.stderr)
                continue
            row = {"generator": g, "preset": preset, "target_n": n, "elements": rec["elements"], "steps": rec["steps"],
                   "dt_ps": rec["dt_ps"],
                   "time_per_step_s": rec["kernel_time_s"] / max(rec["steps"], 1),
                   "element_steps_per_s": rec["element_steps_per_s"], "wall_time_s": rec["wall_time_s"],
                   "neighbors_per_element": rec.get("neighbor_list", {}).get("pairs", 0) / max(rec["elements"], 1),
                   "kernel_share": {k: v["share"] for k, v in rec.get("kernels", {}).items()},
                   "device": rec.get("device"), "threads": rec.get("threads"), "git_hash": bl.git_hash(rec),
                   "command": rec["command"]}
            if gpu and copy_bw:
                row["bandwidth"] = bytes_model.bandwidth_table(rec, copy_bw)
            rows.append(row)
            write_tables(a, backend, gpu, copy_bw, rows)
    stem, meta = write_tables(a, backend, gpu, copy_bw, rows)
    bl.save_plot(plot, stem + ".png", rows, backend, meta)
    print(open(stem + ".md").read())


def write_tables(a, backend, gpu, copy_bw, rows):
    """JSON and Markdown of the rows so far (rewritten after every run, so a run cut
    short by a time limit leaves its finished sizes)."""
    os.makedirs(a.out, exist_ok=True)
    stem = os.path.join(a.out, f"scaling_{backend}" + ("_quick" if a.quick else ""))
    meta = {"cpu": bl.cpu_name(), "gpu": bl.gpu_name() if gpu else None, "backend": backend,
            "copy_bandwidth_GBps": copy_bw or None}
    json.dump({"machine": meta, "rows": rows}, open(stem + ".json", "w"), indent=2)
    with open(stem + ".md", "w") as f:
        f.write(f"# Scaling, {backend} backend\n\nMachine: {meta['cpu']}" + (f"; GPU {meta['gpu']}" if meta["gpu"] else "") +
                f"\nCommand: `perf/scaling.sh {' '.join(sys.argv[1:])}`\n\n")
        f.write("| generator | preset | N | steps | neighbours/element | time/step (s) | element-steps/s | vs paper, per step | top kernels |" + (" fraction of copy bw |" if gpu else "") + "\n")
        f.write("|---|---|---|---|---|---|---|---|---|" + ("---|" if gpu else "") + "\n")
        paper = {(r["generator"], r["target_n"]): r for r in rows if r.get("preset", "paper") == "paper" and "error" not in r}
        for r in rows:
            if "error" in r:
                why = [l for l in r["error"].splitlines() if l.strip()]
                why = next((l for l in why if l.startswith("cntdem:")), why[-1] if why else "")
                f.write(f"| {r['generator']} | {r.get('preset', '')} | {r['target_n']} | failed: {why[:160].replace('|', '/')} |||||||\n")
                continue
            b = paper.get((r["generator"], r["target_n"]))
            vs = f"{r['time_per_step_s'] / b['time_per_step_s']:.2f}x" if b and r.get("preset", "paper") != "paper" else ""
            sh = ", ".join(f"{k} {v:.0%}" for k, v in sorted(r["kernel_share"].items(), key=lambda kv: -kv[1])[:3])
            extra = ""
            if gpu and "bandwidth" in r:
                extra = f" {r['bandwidth']['total'].get('fraction_of_copy', float('nan')):.0%} |"
            f.write(f"| {r['generator']} | {r.get('preset', 'paper')} | {r['elements']} | {r['steps']} | {r['neighbors_per_element']:.1f} | "
                    f"{r['time_per_step_s']:.3e} | {r['element_steps_per_s']:.3e} | {vs} | {sh} |{extra}\n")
    return stem, meta


def plot(path, rows, backend, meta):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if not any("error" not in r for r in rows):
        print(f"[bench] no successful run: {path} not drawn", file=sys.stderr)
        return
    fig, ax = plt.subplots(figsize=(6, 4.5))
    presets = list(dict.fromkeys(r.get("preset", "paper") for r in rows))
    for (g, color), (preset, style) in [(gc, ps) for gc in zip(GENERATORS, ("C0", "C1", "C2"))
                                        for ps in zip(presets, ("o-", "s:", "^-."))]:
        rs = [r for r in rows if r.get("generator") == g and r.get("preset", "paper") == preset and "error" not in r]
        if not rs:
            continue
        ns = [r["elements"] for r in rs]
        ts = [r["time_per_step_s"] for r in rs]
        ax.loglog(ns, ts, style, color=color, label=f"{g} ({preset})")
        # ideal linear scaling through the largest run
        ax.loglog([ns[0], ns[-1]], [ts[-1] * ns[0] / ns[-1], ts[-1]], "--", color=color, alpha=0.5, lw=1)
    ax.plot([], [], "k--", alpha=0.5, lw=1, label="ideal linear (through largest N)")
    ax.set_xlabel("elements N")
    ax.set_ylabel("time per step (s)")
    ax.set_title(f"cntdem scaling, {backend}: " + (meta["gpu"] or meta["cpu"])[:50], fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
