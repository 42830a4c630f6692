#!/usr/bin/env python3
"""The GPU pair kernels' lanes per neighbour row (kernels/row_policy.hpp), swept: the film (or the
bundle, --scenes) at two sizes under both model presets, for each CNTDEM_ROW_LANES value, timed (not profiled) in one run.
lanes = 1 is a thread per row, the layout before lanes existed; "auto" is the default choice.

Writes <out>/row_lanes_<backend>.{json,md}, rewritten after every run.

Usage: perf/row_lanes.py [--scenes film,bundle] [--sizes 1000,1000000] [--lanes auto,1,4,8,16,32] [--out DIR]"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_lib as bl  # noqa: E402
from speed_targets import PRESET_KEYS  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--backend", default="cuda")
    ap.add_argument("--scenes", default="film", help="configs/<scene>.toml, comma-separated")
    ap.add_argument("--sizes", default="1000,1000000")
    ap.add_argument("--lanes", default="auto,1,4,8,16,32")
    ap.add_argument("--presets", default="paper,recommended")
    ap.add_argument("--out", default=os.path.join(bl.ROOT, "perf", "results"))
    a = ap.parse_args()
    binp = bl.binary()
    rows = []
    stem = os.path.join(a.out, f"row_lanes_{a.backend}")
    os.makedirs(a.out, exist_ok=True)
    for scene, n in [(c, int(float(v))) for c in a.scenes.split(",") for v in a.sizes.split(",")]:
        # a dense bundle's step costs about ten film steps
        steps = (3000 if n <= 10 ** 4 else 100) // (10 if scene == "bundle" else 1)
        for p in a.presets.split(","):
            for lanes in a.lanes.split(","):
                if lanes == "auto":
                    os.environ.pop("CNTDEM_ROW_LANES", None)
                else:
                    os.environ["CNTDEM_ROW_LANES"] = lanes
                ov = [f"generator.elements={n}", f"stage[0].steps={steps}", f"model.preset={p}"] + PRESET_KEYS[p] + bl.QUIET_OUTPUT
                try:
                    rec = bl.run(binp, os.path.join(bl.ROOT, "configs", f"{scene}.toml"),
                                 os.path.join(bl.ROOT, "out", "row_lanes", f"{scene}-{n}-{p}-{lanes}"), a.backend, None, ov,
                                 timeout=300, profile=False)
                    rows.append({"scene": scene, "elements": n, "preset": p, "lanes": lanes, "steps": rec["steps"],
                                 "step_s": rec["loop_time_s"] / max(rec["steps"], 1),
                                 "element_steps_per_s": rec["element_steps_per_s"],
                                 "total_energy_eV": rec.get("final", {}).get("total_energy_eV"),
                                 "git_hash": bl.git_hash(rec), "command": "CNTDEM_ROW_LANES=" + lanes + " " + rec["command"]})
                except Exception as e:  # reported, never hidden
                    rows.append({"scene": scene, "elements": n, "preset": p, "lanes": lanes, "error": str(e)[-300:]})
                with open(stem + ".json", "w") as f:
                    json.dump({"gpu": bl.gpu_name(), "cpu": bl.cpu_name(), "rows": rows}, f, indent=2)
                with open(stem + ".md", "w") as f:
                    f.write(f"# Lanes per neighbour row, {a.backend}\n\nMachine: {bl.cpu_name()}; GPU {bl.gpu_name()}\n")
                    f.write(f"Command: `perf/row_lanes.py {' '.join(sys.argv[1:])}`; git "
                            f"{next((r['git_hash'] for r in rows if 'git_hash' in r), '?')}\n\n")
                    f.write("| scene | N | preset | lanes | steps | step (s) | element-steps/s | E_total (eV) |\n|---|---|---|---|---|---|---|---|\n")
                    for r in rows:
                        if "error" in r:
                            f.write(f"| {r['scene']} | {r['elements']} | {r['preset']} | {r['lanes']} | failed: {r['error'][-150:]} |||\n".replace("\n", " ").rstrip() + "\n")
                        else:
                            f.write(f"| {r['scene']} | {r['elements']} | {r['preset']} | {r['lanes']} | {r['steps']} | {r['step_s']:.3e} | "
                                    f"{r['element_steps_per_s']:.3e} | {r['total_energy_eV'] if r['total_energy_eV'] is not None else float('nan'):.10g} |\n")
    print(open(stem + ".md").read())


if __name__ == "__main__":
    main()
