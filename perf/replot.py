#!/usr/bin/env python3
"""Draws the PNG of a benchmark result from its JSON, on a machine with
matplotlib (the GPU machine may have none):

    /usr/bin/python3 perf/replot.py perf/results/backends.json perf/results/scaling_cuda.json ...

backends*.json -> backends*.png (perf/bench_backends.py), scaling_*.json ->
scaling_*.png (perf/scaling.py), next to the JSON."""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_backends  # noqa: E402
import scaling  # noqa: E402

for path in sys.argv[1:]:
    rec = json.load(open(path))
    png = os.path.splitext(path)[0] + ".png"
    name = os.path.basename(path)
    if name.startswith("backends"):
        bench_backends.plot(png, rec["rows"])
    elif name.startswith("scaling"):
        scaling.plot(png, rec["rows"], rec["machine"]["backend"], rec["machine"])
    else:
        sys.exit(f"replot: {path}: not a backends*.json or scaling_*.json result")
    print(f"wrote {png}")
