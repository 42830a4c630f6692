#!/usr/bin/env python3
"""The speed targets, measured side by side in one run, each met or missed with its ratio.

On CUDA: the paper's ring, a step of the 10^3 film, the film and the agglomerate of 10^7
(element-steps/s and the fraction of the card's copy bandwidth), the bundle of 10^6 and 10^7,
and mixed precision against double. On the CPU (OpenMP): the film of 10^5 per core on 1 thread,
the 2-thread efficiency, the recommended model's step against the paper model's, and the ring
on 2 threads. Every scene runs under both model presets (paper and recommended).

Timed runs are not profiled (no fence per kernel group); a second, profiled run of the big
films gives the kernel shares and the bytes each step moves (perf/bytes_model.py). CPU pairs
run alternately (paper, recommended, paper, recommended) and keep the faster of each.

Writes <out>/speed_targets_<backend>.{json,md}, rewritten after every run, so a run cut short
keeps what finished.

Usage: perf/speed_targets.sh [--backend cuda|openmp] [--quick] [--budget SECONDS] [--out DIR]"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_lib as bl  # noqa: E402
import bytes_model  # noqa: E402

PRESETS = ("paper", "recommended")
# A scene's own [vdw] and [time] keys override its preset's (configs/ring.toml states the nearest
# rule and 0.8 dt_c): for "recommended" every knob of the preset is set explicitly, so each run
# measures the model the preset names (src/scene/model_presets.hpp).
PRESET_KEYS = {"paper": [],
               "recommended": ["vdw.rule=multi", "vdw.energy=eq2", "vdw.cutoff=tapered", "time.safety=0.8"]}


def scene_path(name):
    return None if name == "ring" else os.path.join(bl.ROOT, "configs", f"{name}.toml")


class Session:
    def __init__(self, a, binp, backend):
        self.a, self.binp, self.backend = a, binp, backend
        self.t0 = time.time()
        self.runs, self.targets = [], []
        self.copy_bw = a.copy_bandwidth
        self.stem = os.path.join(a.out, f"speed_targets_{backend}" + ("_quick" if a.quick else ""))

    def left(self):
        return self.a.budget - (time.time() - self.t0)

    def run(self, tag, scene, preset, overrides=(), threads=None, profile=False):
        """One cntdem run; its record (or None when it failed or no time was left)."""
        if self.left() < 20:
            self.runs.append({"tag": tag, "preset": preset, "error": "not run: the time budget was spent"})
            return None
        ov = list(overrides) + [f"model.preset={preset}"] + PRESET_KEYS[preset] + bl.QUIET_OUTPUT
        print(f"[speed] {tag} ({preset}) ...", file=sys.stderr, flush=True)
        try:
            rec = bl.run(self.binp, scene_path(scene), os.path.join(bl.ROOT, "out", "speed_targets", tag + "-" + preset),
                         self.backend, threads, ov, timeout=max(30, self.left()), profile=profile)
        except Exception as e:  # reported, never hidden
            self.runs.append({"tag": tag, "preset": preset, "error": str(e)[-500:]})
            self.write()
            return None
        row = {"tag": tag, "preset": preset, "scene": scene, "elements": rec["elements"], "steps": rec["steps"],
               "threads": rec.get("threads"), "device": rec.get("device"), "dt_ps": rec["dt_ps"],
               "wall_time_s": rec["wall_time_s"], "loop_time_s": rec["loop_time_s"],
               "process_wall_s": rec["process_wall_s"], "step_s": rec["loop_time_s"] / max(rec["steps"], 1),
               "element_steps_per_s": rec["element_steps_per_s"], "profiled": profile,
               "total_energy_eV": rec.get("final", {}).get("total_energy_eV"),
               "git_hash": bl.git_hash(rec), "command": rec["command"]}
        if profile:
            row["kernel_share"] = {k: v["share"] for k, v in rec.get("kernels", {}).items()}
            if self.copy_bw:
                row["bandwidth"] = bytes_model.bandwidth_table(rec, self.copy_bw)
        self.runs.append(row)
        self.write()
        return row

    def target(self, what, preset, measured, goal, unit, higher_is_better, note=""):
        met = None if measured is None else (measured >= goal if higher_is_better else measured <= goal)
        ratio = None if measured is None else (measured / goal if higher_is_better else goal / measured)
        self.targets.append({"target": what, "preset": preset, "measured": measured, "goal": goal, "unit": unit,
                             "higher_is_better": higher_is_better, "met": met, "ratio_to_goal": ratio,
                             "note": note})
        self.write()

    def record(self, what, preset, measured, unit, note=""):
        self.targets.append({"target": what, "preset": preset, "measured": measured, "goal": None, "unit": unit,
                             "met": None, "ratio_to_goal": None, "note": note})
        self.write()

    def write(self):
        os.makedirs(self.a.out, exist_ok=True)
        meta = {"cpu": bl.cpu_name(), "gpu": bl.gpu_name() if self.backend == "cuda" else None,
                "cores": os.cpu_count(), "backend": self.backend, "copy_bandwidth_GBps": self.copy_bw or None,
                "command": "perf/speed_targets.sh " + " ".join(sys.argv[1:]),
                "git_hash": next((r["git_hash"] for r in self.runs if "git_hash" in r), "?")}
        with open(self.stem + ".json", "w") as f:
            json.dump({"machine": meta, "targets": self.targets, "runs": self.runs}, f, indent=2)
        with open(self.stem + ".md", "w") as f:
            f.write(f"# Speed targets, {self.backend}\n\n")
            f.write(f"Machine: {meta['cpu']}, {meta['cores']} cores" + (f"; GPU {meta['gpu']}" if meta["gpu"] else "")
                    + (f"; copy bandwidth {self.copy_bw:.0f} GB/s" if self.copy_bw else "") + "\n")
            f.write(f"Command: `{meta['command']}`; git {meta['git_hash']}\n\n")
            f.write("| target | preset | measured | goal | met | ratio to goal | note |\n|---|---|---|---|---|---|---|\n")
            for t in self.targets:
                m = "not measured" if t["measured"] is None else f"{t['measured']:.4g} {t['unit']}"
                g = "" if t["goal"] is None else ("≥ " if t["higher_is_better"] else "≤ ") + f"{t['goal']:.4g} {t['unit']}"
                met = "recorded" if t["goal"] is None else "?" if t["met"] is None else "**met**" if t["met"] else "missed"
                r = "" if t["ratio_to_goal"] is None else f"{t['ratio_to_goal']:.2f}"
                f.write(f"| {t['target']} | {t['preset']} | {m} | {g} | {met} | {r} | {t['note']} |\n")
            f.write("\nRatio to goal: measured/goal where higher is better, goal/measured where lower is; "
                    "≥ 1 means met.\n\n## Runs\n\n")
            f.write("| run | preset | N | threads | steps | dt (fs) | step (s) | element-steps/s | run wall (s) | profiled | top kernels |\n")
            f.write("|---|---|---|---|---|---|---|---|---|---|---|\n")
            for r in self.runs:
                if "error" in r:
                    f.write(f"| {r['tag']} | {r['preset']} | failed: {r['error'][-200:]} |||||||||\n".replace("\n", " ").rstrip() + "\n")
                    continue
                sh = ", ".join(f"{k} {v:.0%}" for k, v in sorted(r.get("kernel_share", {}).items(), key=lambda kv: -kv[1])[:3])
                f.write(f"| {r['tag']} | {r['preset']} | {r['elements']} | {(r['threads'] or '') if self.backend != 'cuda' else ''} | {r['steps']} | "
                        f"{r['dt_ps'] * 1e3:.2f} | {r['step_s']:.3e} | {r['element_steps_per_s']:.3e} | "
                        f"{r['wall_time_s']:.2f} | {'yes' if r['profiled'] else 'no'} | {sh} |\n")


def best(rows):
    rows = [r for r in rows if r]
    return min(rows, key=lambda r: r["step_s"]) if rows else None


def bandwidth_fraction(s, timed, profiled):
    """Modelled bytes per element-step (profiled run) x element-steps/s (timed run) / copy bandwidth."""
    if not (timed and profiled and s.copy_bw and "bandwidth" in profiled):
        return None
    return profiled["bandwidth"]["total"]["bytes_per_element_step"] * timed["element_steps_per_s"] / (s.copy_bw * 1e9)


def gpu_targets(s, q):
    big = 10 ** 5 if q else 10 ** 7
    for p in PRESETS if not q else ():
        r = s.run("ring", "ring", p)
        if p == "paper":
            s.target("the paper's ring on CUDA, whole run", p, r and r["wall_time_s"], 10.0, "s", False)
        else:
            s.record("the ring on CUDA, whole run", p, r and r["wall_time_s"], "s")
    for p in PRESETS:
        r = s.run("film-1e3", "film", p, ["generator.elements=1000", f"stage[0].steps={500 if q else 5000}"])
        s.target("a step of the 10^3 film", p, r and r["step_s"] * 1e6, 40.0, "µs", False)
        # where a small step's time goes (each kernel group fenced: latency included)
        s.run("film-1e3-profiled", "film", p, ["generator.elements=1000", f"stage[0].steps={200 if q else 2000}"],
              profile=True)
    for p in PRESETS:
        # 300 steps: the first list build (~0.2 s at 10^7 on an H100) is then under 2% of the loop,
        # as in any production run
        timed = s.run(f"film-{big:.0e}", "film", p, [f"generator.elements={big}", "stage[0].steps=300"])
        prof = s.run(f"film-{big:.0e}-profiled", "film", p, [f"generator.elements={big}", "stage[0].steps=30"],
                     profile=True)
        goal = 1e9 if p == "paper" else 6e8
        s.target(f"film {big:.0e}, element-steps/s", p, timed and timed["element_steps_per_s"], goal, "/s", True)
        s.target(f"film {big:.0e}, fraction of the copy bandwidth", p, bandwidth_fraction(s, timed, prof), 0.40, "",
                 True, "modelled bytes of the profiled run at the timed run's rate")
    for p in PRESETS:
        r = s.run(f"agglomerate-{big:.0e}", "agglomerate", p, [f"generator.elements={big}", "stage[0].steps=300"])
        if p == "paper":
            s.target(f"agglomerate {big:.0e}, element-steps/s", p, r and r["element_steps_per_s"], 2e9, "/s", True)
        else:
            s.record(f"agglomerate {big:.0e}, element-steps/s", p, r and r["element_steps_per_s"], "/s")
    for n in ([10 ** 4] if q else [10 ** 6, 10 ** 7]):
        for p in PRESETS:
            r = s.run(f"bundle-{n:.0e}", "bundle", p, [f"generator.elements={n}", "stage[0].steps=30"])
            s.record(f"bundle {n:.0e}, element-steps/s", p, r and r["element_steps_per_s"], "/s",
                     "" if r else "failed: see the runs")
    mid = 10 ** 4 if q else 10 ** 6
    for p in PRESETS:
        d = s.run(f"film-{mid:.0e}-double", "film", p, [f"generator.elements={mid}", "stage[0].steps=200"])
        m = s.run(f"film-{mid:.0e}-mixed", "film", p, [f"generator.elements={mid}", "stage[0].steps=200",
                                                         "precision.forces=mixed"])
        if d and m:
            s.record(f"film {mid:.0e}, mixed precision speed-up over double", p,
                     m["element_steps_per_s"] / d["element_steps_per_s"], "x",
                     f"relative difference of E_total after 200 steps: "
                     f"{abs(m['total_energy_eV'] - d['total_energy_eV']) / abs(d['total_energy_eV']):.1e}")


def cpu_targets(s, q):
    n = 10 ** 4 if q else 10 ** 5
    steps = 20 if q else 200
    reps = 1 if q else 2
    runs = {}
    for _ in range(reps):  # alternate the presets and thread counts, keep the faster of each
        for t in (1, 2):
            for p in PRESETS:
                runs.setdefault((t, p), []).append(
                    s.run(f"film-{n:.0e}-{t}t", "film", p, [f"generator.elements={n}", f"stage[0].steps={steps}"], t))
    b = {k: best(v) for k, v in runs.items()}
    one, two = b[(1, "paper")], b[(2, "paper")]
    s.target(f"film {n:.0e}, element-steps/s per core, 1 thread", "paper", one and one["element_steps_per_s"], 3e6,
             "/s", True)
    s.record(f"film {n:.0e}, element-steps/s per core, 1 thread", "recommended",
             b[(1, "recommended")] and b[(1, "recommended")]["element_steps_per_s"], "/s")
    for p in PRESETS:
        o, w = b[(1, p)], b[(2, p)]
        s.target(f"film {n:.0e}, 2-thread efficiency", p,
                 o and w and w["element_steps_per_s"] / o["element_steps_per_s"] / 2, 0.85, "", True)
    for t in (1, 2):
        pa, re = b[(t, "paper")], b[(t, "recommended")]
        ratio = pa and re and re["step_s"] / pa["step_s"]
        per_ps = ratio and ratio * pa["dt_ps"] / re["dt_ps"]
        s.target(f"film {n:.0e}, recommended step / paper step, {t} thread(s)", "recommended", ratio, 1.5, "x",
                 False, per_ps and f"per simulated ps: {per_ps:.2f}x (dt {re['dt_ps'] * 1e3:.2f} against "
                                   f"{pa['dt_ps'] * 1e3:.2f} fs)")
    if not q:
        for p in PRESETS:
            r = s.run("ring-2t", "ring", p, threads=2)
            s.target("the ring on 2 threads, whole run", p, r and r["wall_time_s"], 30.0, "s", False)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--backend", default="")
    ap.add_argument("--quick", action="store_true", help="small sizes, for a smoke test")
    ap.add_argument("--budget", type=float, default=3600, help="seconds; runs that would start after it are skipped")
    ap.add_argument("--copy-bandwidth", type=float, default=0, help="GB/s; default: `cntdem bandwidth` on CUDA")
    ap.add_argument("--out", default=os.path.join(bl.ROOT, "perf", "results"))
    a = ap.parse_args()
    binp = bl.binary()
    avail = bl.backends(binp)
    backend = a.backend or ("cuda" if "cuda" in avail else "openmp")
    if backend not in avail:
        sys.exit(f"speed_targets: backend {backend} is not compiled into {binp} (it has: {', '.join(avail)})")
    if backend == "cuda" and not a.copy_bandwidth:
        from bench_backends import measure_copy_bandwidth
        a.copy_bandwidth = measure_copy_bandwidth(binp)
    s = Session(a, binp, backend)
    (gpu_targets if backend == "cuda" else cpu_targets)(s, a.quick)
    s.write()
    print(open(s.stem + ".md").read())


if __name__ == "__main__":
    main()
