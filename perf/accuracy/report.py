"""Tables (Markdown, CSV, JSON) and pictures (Pareto front, Fig. 3) of the accuracy study."""
import csv
import json
import math
import os
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
# Differences below this are floating-point rounding (sums in another order), not model error.
ROUNDING = 1e-9


def _fmt(x, digits=3):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    if x == 0:
        return "0"
    if abs(x) >= 1e4 or abs(x) < 1e-3:
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}g}"


def _pct(x):
    if x is None or not math.isfinite(x):
        return "–"
    return f"{100 * x:.2g}%" if x >= 1e-4 else f"{100 * x:.1e}%"


def evaluate(rows, obs_list, results, analytic, na=()):
    """Per (setting, observable): value, error vs the reference and vs the analytic value, time."""
    table = {}
    for o in obs_list:
        base = results.get(("baseline", o.id))
        ref = results.get(("reference", o.id))
        ref_m = ref["measure"] if ref and ref["status"] == "ok" else None
        if ref and ref["status"] == "same" and base and base["status"] == "ok":
            ref_m = base["measure"]
        for row in rows:
            r = results.get((row["id"], o.id))
            status = r["status"] if r else ("not available" if row["id"] in na else "not run")
            e = dict(status=status, message=(r or {}).get("message", ""))
            src = r
            if r and r["status"] == "same":
                src = base  # knob not used here: the baseline's numbers
            if src and src.get("status") == "ok":
                m = src["measure"]
                e.update(value=o.summary(m), wall_s=src["wall_s"], steps=src["steps"], measure=m)
                if ref_m is not None:
                    err = o.error(m, ref_m)
                    e["err_ref"] = 0.0 if err < ROUNDING else err
                an = analytic.get(o.id) or (o.analytic_of(m) if hasattr(o, "analytic_of") else None)
                if an is not None:
                    e["err_analytic"] = o.error(m, an)
            table[(row["id"], o.id)] = e
    return table


def pareto_front(points):
    """Indices of the points no other point beats in both time and error (lower is better)."""
    front = []
    for i, (t, e) in enumerate(points):
        dominated = any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for j, (t2, e2) in enumerate(points) if j != i)
        if not dominated:
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


def plot_pareto(path, rows, obs_list, table, meta):
    n = len(obs_list)
    cols = 3 if n > 2 else n
    nrows = (n + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(5.0 * cols, 4.2 * nrows), squeeze=False)
    fronts = {}
    for ax, o in zip(axes.flat, obs_list):
        pts, labels = [], []
        for row in rows:
            e = table[(row["id"], o.id)]
            if e["status"] != "ok" or "err_ref" not in e:  # 'same': a duplicate of the baseline point
                continue
            pts.append((e["wall_s"], e["err_ref"]))
            labels.append(row["id"])
        if not pts:
            ax.set_title(o.title + " (no data)")
            continue
        nonzero = [p[1] for p in pts if p[1] > 0]
        floor = (min(nonzero) / 3) if nonzero else 1e-6
        shown = [(t, max(err, floor)) for t, err in pts]
        front = pareto_front(pts)
        fronts[o.id] = [labels[i] for i in front]
        for i, ((t, err), lab) in enumerate(zip(shown, labels)):
            on = i in front
            marker = "v" if pts[i][1] == 0 else "o"
            ax.plot(t, err, marker, ms=7 if on else 5, color="tab:red" if on else "tab:blue",
                    mfc="tab:red" if on else "none")
            ax.annotate(lab, (t, err), textcoords="offset points", xytext=(4, 3), fontsize=6.5,
                        color="tab:red" if on else "0.3")
        ref = table.get(("reference", o.id), {})
        if ref.get("err_analytic"):
            ax.axhline(max(ref["err_analytic"], floor), color="0.5", ls="--", lw=0.8)
            ax.annotate("reference vs analytic", (ax.get_xlim()[0], max(ref["err_analytic"], floor)),
                        textcoords="offset points", xytext=(2, 2), fontsize=6.5, color="0.4")
        fx = [shown[i][0] for i in front]
        fy = [shown[i][1] for i in front]
        ax.step(fx, fy, where="post", color="tab:red", lw=1.2, alpha=0.7)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("error vs reference")
        ax.set_title(o.title, fontsize=10)
        ax.grid(True, which="both", alpha=0.2)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle(f"cntdem: error against the most accurate setting vs wall time ({meta['mode']} mode; red: Pareto "
                 f"front; ▼ error 0, drawn at the floor; dashed: the reference's own error vs theory)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return fronts


def plot_vdw_curves(path, rows, table, analytic):
    """The simulated V(D) per length (static two-tube runs) of every setting against Eq. (2):
    Fig. 3 as the program computes it, and its error."""
    an = analytic.get("vdw_curve", {}).get("curves")
    if not an:
        return False
    labels = list(an)
    fig, axes = plt.subplots(2, len(labels), figsize=(max(6.0, 4.6 * len(labels)), 6.4), squeeze=False, sharex="col")
    for c, lab in enumerate(labels):
        ax, ex = axes[0][c], axes[1][c]
        D = [p[0] for p in an[lab]]
        V2 = [p[1] for p in an[lab]]
        depth = abs(min(V2))
        ax.plot(D, V2, "k-", lw=1.6, label="Eq. (2), continuum")
        for k, row in enumerate(rows):
            e = table.get((row["id"], "vdw_curve"), {})
            if e.get("status") != "ok":
                continue
            pts = e["measure"]["curves"].get(lab)
            if not pts:
                continue
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", ms=3.5, mfc="none", label=row["id"],
                    color=f"C{k % 10}")
            ex.plot([p[0] for p in pts], [100 * (p[1] - v) / depth for p, v in zip(pts, V2)], "o-", ms=3, lw=0.8,
                    color=f"C{k % 10}", mfc="none")
        ax.set_title(f"{lab} Å", fontsize=10)
        ax.set_ylabel("V per length (eV/Å)")
        ax.axhline(0, color="0.7", lw=0.6)
        ex.axhline(0, color="0.7", lw=0.6)
        ex.set_xlabel("D = L/r − 2")
        ex.set_ylabel("(V − V_Eq2) / |min V_Eq2| (%)")
        ax.set_xscale("log")
        if c == 0:
            ax.legend(fontsize=6.5)
    fig.suptitle("V(D) measured in the program (two fixed parallel tubes) vs Eq. (2)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def write_all(out, rows, obs_list, results, analytic, meta, binary):
    os.makedirs(out, exist_ok=True)
    table = evaluate(rows, obs_list, results, analytic, meta["not_available"])
    fronts = plot_pareto(os.path.join(out, "pareto.png"), rows, obs_list, table, meta)
    plot_vdw_curves(os.path.join(out, "vdw_curves.png"), rows, table, analytic)
    # Fig. 3 replica: the program's own command (Eq. 2 quadrature vs Eq. 1) and tools/plot_fig3.py
    p = subprocess.run([binary, "fig3", "--out", out], capture_output=True, text=True)
    meta["fig3"] = "ok" if p.returncode == 0 and os.path.exists(os.path.join(out, "fig3.png")) else p.stderr[-500:]
    device = next((r.get("device") for r in results.values() if r.get("device")), "unknown")
    meta["device"] = device

    with open(os.path.join(out, "accuracy.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["setting", "knob", "value", "observable", "status", "value_summary", "unit", "err_vs_reference",
                    "err_vs_analytic", "wall_s", "steps", "note"])
        for row in rows:
            for o in obs_list:
                e = table[(row["id"], o.id)]
                w.writerow([row["id"], row["knob"], row["value"], o.id, e["status"], e.get("value", ""), o.unit,
                            e.get("err_ref", ""), e.get("err_analytic", ""), e.get("wall_s", ""), e.get("steps", ""),
                            e.get("message", "")[:300]])

    js = dict(meta=meta, settings=[{k: v for k, v in r.items()} for r in rows],
              observables=[dict(id=o.id, title=o.title, unit=o.unit, error=o.error_note) for o in obs_list],
              analytic=analytic, pareto_front=fronts,
              results=[dict(setting=s, observable=o, **{k: v for k, v in e.items()}) for (s, o), e in table.items()])
    with open(os.path.join(out, "accuracy.json"), "w") as f:
        json.dump(js, f, indent=1, default=str)

    with open(os.path.join(out, "accuracy.md"), "w") as f:
        f.write(markdown(rows, obs_list, table, analytic, meta, fronts))
    return table


def markdown(rows, obs_list, table, analytic, meta, fronts):
    L = []
    L.append(f"# Accuracy and cost ({meta['mode']} mode)\n")
    L.append(f"Machine: {meta.get('device', '?')}, {meta['cores']} cores; runs {meta['jobs']} at a time, "
             f"{meta['threads']} thread(s) each. Load average (1/5/15 min) at start {meta['load_average_start']}, "
             f"at end {meta['load_average_end']} (the machine is shared: times are indicative, ±15% or worse "
             f"under load). Build {meta['git']}; started {meta['started']}, total {meta['total_wall_s']:.0f} s.\n")
    L.append(f"Command: `{meta['command']}`\n")
    L.append("Errors are against the **reference** (the most accurate available value of every knob, "
             "combined) and against the **analytic** value where one exists; time is the sum of the wall times "
             "the runs of that observable report (`run.json` `wall_time_s`). `=` means the knob is not used by "
             "that observable (its result is the baseline's).\n")
    # summary: one row per setting, per observable "err_ref / time"
    head = "| setting | knob = value | " + " | ".join(o.title for o in obs_list) + " |"
    L.append("## Error vs reference / wall time\n")
    L.append(head)
    L.append("|" + "---|" * (2 + len(obs_list)))
    for row in rows:
        cells = []
        for o in obs_list:
            e = table[(row["id"], o.id)]
            if e["status"] == "same":
                cells.append("=")
            elif e["status"] == "ok":
                star = "**" if row["id"] in fronts.get(o.id, []) else ""
                cells.append(f"{star}{_pct(e.get('err_ref'))}{star} / {e['wall_s']:.1f} s")
            else:
                cells.append(e["status"])
        L.append(f"| {row['id']} | {row['knob']} = {row['value']} | " + " | ".join(cells) + " |")
    L.append("\nBold: on the Pareto front of that observable (no other setting is both faster and more accurate).\n")
    # per observable detail
    for o in obs_list:
        L.append(f"## {o.title}\n")
        L.append(f"Error measure: {o.error_note}. Unit of the value: {o.unit}.\n")
        an = analytic.get(o.id)
        if an:
            L.append("Analytic: " + ", ".join(f"{k} = {_fmt(v, 5)}" for k, v in an.items() if not isinstance(v, dict))
                     + ("" if o.id != "vdw_curve" else "Eq. (2) over the whole line, per length (trapezoidal "
                        "quadrature, checked against `cntdem fig3`)") + "\n")
        L.append("| setting | status | value | err vs analytic | err vs reference | wall s | steps | detail |")
        L.append("|---|---|---|---|---|---|---|---|")
        for row in rows:
            e = table[(row["id"], o.id)]
            detail = _detail(o, e)
            L.append(f"| {row['id']} | {e['status']} | {_fmt(e.get('value'), 6)} | {_pct(e.get('err_analytic'))} | "
                     f"{_pct(e.get('err_ref'))} | {_fmt(e.get('wall_s'))} | {e.get('steps', '')} | {detail} |")
        L.append("")
    L.append("## Settings\n")
    L.append("| id | knob | value | scene overrides |")
    L.append("|---|---|---|---|")
    for row in rows:
        ov = ", ".join(f"`{k} = {v}`" for k, v in row["overrides"].items()) or "(none: the paper baseline)"
        if row.get("ring_overrides") is not None and row["ring_overrides"] != row["overrides"]:
            ov += "; ring: " + (", ".join(f"`{k} = {v}`" for k, v in row["ring_overrides"].items()) or "(none)")
        L.append(f"| {row['id']} | {row['knob']} | {row['value']} | {ov} |")
    if meta["not_available"]:
        L.append("\nNot available in this build (the program refused the key or option):\n")
        for s, w in meta["not_available"].items():
            L.append(f"- `{s}`: {w[:240]}")
    L.append("")
    return "\n".join(L) + "\n"


def _detail(o, e):
    m = e.get("measure")
    if e["status"] not in ("ok", "same"):
        return e.get("message", "")[:160].replace("|", "/")
    if not m:
        return ""
    if o.id == "adhesion":
        return f"spacing {m['spacing']:.4f} A" + ("" if m.get("converged", True) else ", not converged")
    if o.id == "sliding":
        return f"E(s) spread {(max(m['energies']) - min(m['energies'])) * 1e3:.3g} meV"
    if o.id == "cantilever":
        return f"EB {m['euler_bernoulli']:.4f}, Timoshenko {m['timoshenko']:.4f} A"
    if o.id == "frequency":
        return (f"EB {m['euler_bernoulli']:.5f}, Timoshenko {m['timoshenko']:.5f}, model continuum "
                f"{m['model_continuum']:.5f} 1/ps; fit rms {m['fit_rms_relative']:.1e}")
    if o.id == "ring":
        return f"overlap {m['overlap']:.1f} nm, {'closed' if m['closed'] else 'OPEN'}, {m['contact_elements']} in contact"
    if o.id == "film":
        return (f"{m['elements']} elements, dt {m['dt_fs']:.2f} fs, {m['step_s'] * 1e3:.2f} ms per step "
                f"({m['element_steps_per_s']:.3g} element-steps/s)")
    if o.id == "vdw_curve":
        return ""
    return ""
