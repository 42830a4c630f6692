#!/usr/bin/python3
"""Checks the outputs of an accuracy study (used by the ctest of `--quick`).

    /usr/bin/python3 perf/accuracy/check_outputs.py DIR

Fails (exit 1, listing every problem) unless DIR has accuracy.md/.csv/.json,
pareto.png and fig3.png; every observable has a completed baseline and a
non-empty Pareto front; every error of a completed run is finite and >= 0;
and the baseline agrees with what the paper's model is known to give (a
physics sanity check, so a study that runs but measures nonsense fails too).
"""
import csv
import json
import math
import os
import sys

PNG = b"\x89PNG\r\n\x1a\n"


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    d = argv[1]
    bad = []
    for name in ("accuracy.md", "accuracy.csv", "accuracy.json", "pareto.png", "fig3.png", "fig3.csv"):
        p = os.path.join(d, name)
        if not os.path.isfile(p) or os.path.getsize(p) == 0:
            bad.append(f"missing or empty: {name}")
        elif name.endswith(".png"):
            with open(p, "rb") as f:
                if f.read(8) != PNG:
                    bad.append(f"not a PNG: {name}")
    if bad:
        sys.exit("\n".join(bad))
    with open(os.path.join(d, "accuracy.json")) as f:
        js = json.load(f)
    results = {(r["setting"], r["observable"]): r for r in js["results"]}
    obs = [o["id"] for o in js["observables"]]
    for o in obs:
        b = results.get(("baseline", o))
        if not b or b["status"] != "ok":
            bad.append(f"{o}: baseline did not complete ({b and b['status']}: {b and b.get('message')})")
        if not js["pareto_front"].get(o):
            bad.append(f"{o}: empty Pareto front")
    for (s, o), r in results.items():
        if r["status"] in ("error",):
            bad.append(f"{s}/{o}: {r['status']}: {r.get('message')}")
        if r["status"] == "ok":
            for k in ("err_ref", "err_analytic", "wall_s"):
                if k in r and not (isinstance(r[k], (int, float)) and math.isfinite(r[k]) and r[k] >= 0):
                    bad.append(f"{s}/{o}: {k} = {r[k]!r}")
            if "err_ref" not in r:
                bad.append(f"{s}/{o}: no error against the reference")
    rows = list(csv.DictReader(open(os.path.join(d, "accuracy.csv"))))
    if len(rows) != len(results):
        bad.append(f"accuracy.csv has {len(rows)} rows, accuracy.json {len(results)}")

    # physics of the paper baseline (Eq. 1, nearest rule, incremental bonds, leapfrog)
    def base(o, key="err_analytic"):
        r = results.get(("baseline", o), {})
        return r.get(key), r.get("measure") or {}

    e, _ = base("vdw_curve")
    if e is not None and not 0.005 < e < 0.15:  # Eq. (1) vs Eq. (2): 3-5% of the well depth (docs/model.md)
        bad.append(f"vdw_curve: baseline Eq. (1) vs Eq. (2) error {e:.3g} outside (0.5%, 15%)")
    _, m = base("adhesion")
    if m and abs(m["spacing"] - 23.919) > 0.03:  # settles at the Eq. (1) minimum L0 = 23.919 A
        bad.append(f"adhesion: baseline spacing {m['spacing']:.4f} A, Eq. (1) L0 = 23.919 A")
    e, _ = base("cantilever")
    if e is not None and e > 0.01:  # Timoshenko within 1% (tests/test_beam_theory: 0.5% at 41 elements)
        bad.append(f"cantilever: baseline {e:.3g} off Timoshenko")
    _, m = base("frequency")
    if m and not 0.75 < m["frequency"] / m["euler_bernoulli"] < 1.0:  # rotary inertia, shear: below EB
        bad.append(f"frequency: baseline / Euler-Bernoulli = {m['frequency'] / m['euler_bernoulli']:.3f}")
    _, m = base("ring")
    if m and not m.get("closed"):
        bad.append("ring: the baseline ring did not close")
    if bad:
        print("\n".join(bad))
        return 1
    print(f"accuracy outputs in {d}: OK ({len(results)} results, {len(obs)} observables)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
