#!/usr/bin/python3
"""What accuracy costs in time: the cntdem accuracy study.

    /usr/bin/python3 perf/accuracy/accuracy.py [--quick] [--out DIR] [--jobs N]
    (or `cntdem accuracy [--quick] [--out DIR]`, or perf/accuracy/run.sh)

For every knob setting of settings.py (one knob at a time from the paper
baseline, plus the most accurate combination as the reference and a
candidate default) it runs the observables of observables.py with
`cntdem run SCENE --out D --quiet --no-plots`, reads each run.json, and writes
to DIR: accuracy.md, accuracy.csv, accuracy.json (table of error and time per
setting), pareto.png (error against time, the front marked) and fig3.png /
fig3.csv (Fig. 3: Eq. 2 vs Eq. 1 for three radii, from `cntdem fig3`).

A setting whose scene keys or options the program does not have yet is
reported "not available"; everything else that fails is reported, not fatal.
Runs go `--jobs` at a time (default 2), each on `--threads` threads (default 1),
so that two runs share this 2-core machine; the time of a setting is the sum of
the wall times its runs report (run.json wall_time_s).
"""
import argparse
import concurrent.futures as cf
import datetime
import json
import os
import shutil
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import observables  # noqa: E402
import report  # noqa: E402
import scenes  # noqa: E402
import settings as knobs  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))

# Sizes. Full: the paper's tube and scenes; quick: small enough for a CI smoke test.
FULL = dict(vdw_radii=["r=3.39", "r=6.78", "r=10.17"], vdw_points=10, pair_short_A=120.0, pair_long_A=240.0,
            eq2_grid=512, slide_points=5, slide_long_A=300.0, slide_short_A=120.0,
            beam_A=202.4, swing_ps=205.0, sample_ps=0.25,
            ring_A=5060.0, ring_bend_ps=221.4, ring_slide_ps=2767.5, ring_settle_ps=332.1,
            film_elements=20000, film_ps=3.0)
QUICK = dict(vdw_radii=["r=10.17"], vdw_points=4, pair_short_A=120.0, pair_long_A=240.0,
             eq2_grid=256, slide_points=3, slide_long_A=240.0, slide_short_A=101.2,
             beam_A=101.2, swing_ps=55.0, sample_ps=0.1,
             ring_A=4048.0, ring_cells=4, ring_bend_ps=100.0, ring_slide_ps=150.0, ring_settle_ps=30.0,
             film_elements=2000, film_ps=0.5,
             reference_skip=["dt-0.25", "cells-1"])


class NotAvailable(Exception):
    pass


class RunFailed(Exception):
    pass


class SceneBug(Exception):
    pass


def classify_failure(stderr, overrides):
    """Why a `cntdem run` returned non-zero: a knob the program lacks, a failed run, or a bad scene."""
    msg = " ".join(l.strip() for l in stderr.strip().splitlines() if "Kokkos::OpenMP" not in l and
                   "OMP_PROC_BIND" not in l and "For best" not in l and "For unit" not in l and "In general" not in l)
    if "unknown option" in msg:
        return NotAvailable(msg[:msg.find("usage:")].strip() if "usage:" in msg else msg)
    if "run failed" in msg:
        return RunFailed(msg)
    leaves = [k.partition(".")[2] for k in overrides if k != "cli"]
    values = [str(v) for k, v in overrides.items() if k != "cli"]
    if any(f".{l}'" in msg or f"'{l}'" in msg for l in leaves) or any(f'"{v}"' in msg for v in values):
        return NotAvailable(msg)
    return SceneBug(msg)


class Runner:
    def __init__(self, binary, out, threads):
        self.binary, self.out, self.threads = binary, out, threads

    def run(self, sc, run_dir, overrides):
        os.makedirs(run_dir, exist_ok=True)
        path = os.path.join(run_dir, "scene.toml")
        with open(path, "w") as f:
            f.write(scenes.to_toml(sc))
        cmd = [self.binary, "run", path, "--out", run_dir, "--quiet", "--no-plots", "--overwrite", "--threads", str(self.threads)]
        cmd += list(overrides.get("cli", []))
        env = dict(os.environ, OMP_PROC_BIND="false")
        t0 = time.monotonic()
        p = subprocess.run(cmd, capture_output=True, text=True, env=env)
        elapsed = time.monotonic() - t0
        if p.returncode != 0:
            raise classify_failure(p.stderr + p.stdout, overrides)
        with open(os.path.join(run_dir, "run.json")) as f:
            rec = json.load(f)
        if rec.get("status") != "completed":
            raise RunFailed(rec.get("status", "no status"))
        t0 = sc["tube"][0] if sc["tube"] else {"preset": "paper-mwcnt"}  # a generated scene has none
        rec["_spacing_A"] = scenes.spacing(t0, int(t0.get("cells_per_element", 2)))
        rec["_elements"] = [t["elements"] for t in sc["tube"]] or [rec["elements"]]
        rec["_process_s"] = elapsed
        return rec


def run_observable(runner, obs, sid, overrides, base_dir):
    """All runs of one observable for one setting -> result dict."""
    res = {"setting": sid, "observable": obs.id, "wall_s": 0.0, "process_s": 0.0, "steps": 0, "runs": 0}
    recs = {}
    applied = set()
    try:
        for r in obs.runs():
            sc, used = scenes.apply_overrides(r.scene, overrides, obs.ignore)
            applied.update(used)
            if sid != "baseline" and not used and "cli" not in overrides:
                res.update(status="same", message="knob not used by this observable: the baseline's result")
                return res
            d = os.path.join(base_dir, sid, obs.id, r.name)
            dt = None
            if r.timed:  # one step per stage first, to learn dt, then the stages by simulated time
                dt = runner.run(scenes.probe(sc), d + "_probe", overrides)["dt_ps"]
            sc = scenes.resolve(sc, dt)
            rec = runner.run(sc, d, overrides)
            recs[r.name] = rec
            res["wall_s"] += rec["wall_time_s"]
            res["process_s"] += rec["_process_s"]
            res["steps"] += rec["steps"]
            res["runs"] += 1
            res.setdefault("dt_ps", rec["dt_ps"])
            res.setdefault("threads", rec["threads"])
            res.setdefault("device", rec["device"])
        res["measure"] = obs.measure(recs)
        res["status"] = "ok"
    except NotAvailable as e:
        res.update(status="not available", message=str(e))
    except RunFailed as e:
        res.update(status="failed", message=str(e))
    except Exception as e:  # a bug in the study or the program: report it, keep going
        res.update(status="error", message=f"{type(e).__name__}: {e}")
    res["applied"] = sorted(applied)
    return res


def probe_availability(runner, base_dir):
    """Which settings the program accepts: each on a one-step two-tube scene
    that has every section (bonds, vdw, damping, time, a relax stage)."""
    avail, why = set(), {}
    for sid, _, _, ov, _, _ in knobs.SETTINGS:
        sc, _ = scenes.apply_overrides(scenes.two_tubes(120.0), ov)
        try:
            runner.run(scenes.probe(sc), os.path.join(base_dir, "_probe", sid), ov)
            avail.add(sid)
        except NotAvailable as e:
            why[sid] = str(e)
        except (RunFailed, SceneBug) as e:
            why[sid] = f"probe failed: {e}"
    return avail, why


def load_average():
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="tiny sizes and few settings (CI smoke test, ~1-2 min)")
    ap.add_argument("--out", default=None, help="output folder (default out/accuracy or out/accuracy-quick)")
    ap.add_argument("--cntdem", default=os.path.join(ROOT, "build", "cntdem"), help="the cntdem binary")
    ap.add_argument("--jobs", type=int, default=2, help="runs at a time (default 2)")
    ap.add_argument("--threads", type=int, default=1, help="threads per run (default 1)")
    ap.add_argument("--settings", default=None, help="comma-separated setting ids (default: all of the mode)")
    ap.add_argument("--observables", default=None, help="comma-separated observable ids (default: all)")
    ap.add_argument("--keep-runs", action="store_true", help="keep the per-run folders (DIR/runs)")
    args = ap.parse_args(argv)

    cfg = QUICK if args.quick else FULL
    mode = "quick" if args.quick else "full"
    out = os.path.abspath(args.out or os.path.join("out", "accuracy-quick" if args.quick else "accuracy"))
    runs_dir = os.path.join(out, "runs")
    shutil.rmtree(runs_dir, ignore_errors=True)
    os.makedirs(runs_dir, exist_ok=True)
    if not os.access(args.cntdem, os.X_OK):
        sys.exit(f"accuracy: no cntdem binary at {args.cntdem} (build it: ./scripts/build.sh cntdem)")
    runner = Runner(args.cntdem, out, args.threads)
    t_start = time.monotonic()
    load_start = load_average()
    started = datetime.datetime.now().astimezone().isoformat(timespec="seconds")

    # 1. which knobs exist in this build
    avail, na_why = probe_availability(runner, runs_dir)
    print(f"accuracy ({mode}): available: {', '.join(s for s, *_ in knobs.SETTINGS if s in avail)}")
    for s, w in na_why.items():
        print(f"  not available: {s}: {w}")

    # 2. the settings to run: single knobs, the reference and the candidate default
    chosen = [s for s in knobs.SETTINGS if (s[4] or not args.quick)]
    if args.settings:
        wanted = args.settings.split(",")
        chosen = [s for s in knobs.SETTINGS if s[0] in wanted]
    ref_ov, ref_used = knobs.combine([i for i in knobs.REFERENCE_FROM if i not in cfg.get("reference_skip", [])],
                                     avail)
    ring_ref_ov, ring_ref_used = knobs.combine([i for i in knobs.REFERENCE_FROM if i not in knobs.RING_REFERENCE_SKIP],
                                               avail)
    rec_ov, rec_used = knobs.combine(knobs.RECOMMENDED_FROM, avail)
    near_ov, near_used = knobs.combine(knobs.CANDIDATE_NEAREST_FROM, avail)
    rows = [dict(id=s[0], knob=s[1], value=s[2], overrides=s[3], ring=s[5]) for s in chosen]
    rows.append(dict(id="reference", knob="most accurate", value=" + ".join(ref_used) or "baseline",
                     overrides=ref_ov, ring=True, ring_overrides=ring_ref_ov,
                     ring_value=" + ".join(ring_ref_used) or "baseline"))
    rows.append(dict(id="recommended", knob="candidate default", value=" + ".join(rec_used) or "baseline",
                     overrides=rec_ov, ring=True))
    rows.append(dict(id="candidate-nearest", knob="candidate default", value=" + ".join(near_used) or "baseline",
                     overrides=near_ov, ring=True))
    obs_list = [o(cfg) for o in observables.ALL]
    if args.observables:
        obs_list = [o for o in obs_list if o.id in args.observables.split(",")]

    # 3. the runs, biggest first so the long rings overlap the small runs
    tasks = []
    for row in rows:
        if row["id"] not in avail and row["id"] not in knobs.CANDIDATES + ("baseline",):
            continue
        for o in obs_list:
            if o.id == "ring" and not (args.quick or row["ring"]):
                continue
            ov = row.get("ring_overrides", row["overrides"]) if o.id == "ring" else row["overrides"]
            weight = o.cost * (3 if row["id"] == "reference" else 1)
            tasks.append((weight, row["id"], o, ov))
    tasks.sort(key=lambda t: -t[0])
    results = {}
    with cf.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futs = {pool.submit(run_observable, runner, o, sid, ov, runs_dir): (sid, o.id) for _, sid, o, ov in tasks}
        for n, f in enumerate(cf.as_completed(futs), 1):
            r = f.result()
            results[(r["setting"], r["observable"])] = r
            print(f"  [{n}/{len(tasks)}] {r['setting']:<16} {r['observable']:<11} {r['status']:<14} "
                  f"{r['wall_s']:8.2f} s  {r.get('message', '')[:100]}", flush=True)

    # the analytic values need a little numerics (Eq. 2 quadrature, Timoshenko modes)
    analytic = {}
    for o in obs_list:
        a = o.analytic()
        if a is not None:
            analytic[o.id] = a
    meta = dict(mode=mode, started=started, finished=datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
                total_wall_s=time.monotonic() - t_start, load_average_start=load_start, load_average_end=load_average(),
                cores=os.cpu_count(), jobs=args.jobs, threads=args.threads, cntdem=args.cntdem,
                command=" ".join(["perf/accuracy/accuracy.py"] + (argv if argv is not None else sys.argv[1:])),
                not_available=na_why, available=sorted(avail), config=cfg,
                git=subprocess.run(["git", "-C", ROOT, "describe", "--always", "--dirty"], capture_output=True,
                                   text=True).stdout.strip())
    report.write_all(out, rows, obs_list, results, analytic, meta, args.cntdem)
    if not args.keep_runs:
        shutil.rmtree(runs_dir, ignore_errors=True)
    print(f"accuracy: wrote {out}/accuracy.md, accuracy.csv, accuracy.json, pareto.png, fig3.png "
          f"in {time.monotonic() - t_start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
