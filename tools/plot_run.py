#!/usr/bin/python3
"""Plot a cntdem run from its H5MD file.

    /usr/bin/python3 tools/plot_run.py OUTDIR [--h5 NAME]

Writes into OUTDIR
  energy_history.png  every /observables series against time; the series in eV
                      overlaid in the first panel, then one panel per series
  configuration.png   first and last frame viewed down the axis of least spread
                      of the positions: each element a filled circle of the tube
                      radius r (yellow) over a faint circle of the element
                      radius R (blue, the vdW cutoff radius); axes in nm
and, where run.json has them: force_strain.png (fracture), stress_strain.png
(a strained box), moment_curvature.png (analysis "bending"), bundles.png (the
bundle statistics over time) and network.png (the last frame coloured by
bundle; analysis "bundles")

and prints the paths written. Works on a file that is still being written.
"""

import argparse
import json
import os
import pathlib
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend first)
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

PARTICLES = "particles/tubes"


MAX_STAGE_PANELS = 4


def save_figure(fig, path, **options):
    """PNG into a new file beside `path`, then renamed over it: never written
    through a link planted under either name, never left half-written."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        os.unlink(tmp)
    except FileNotFoundError:
        pass
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
    with os.fdopen(fd, "wb") as fh:
        fig.savefig(fh, format="png", **options)
    os.replace(tmp, path)


def text(value):
    """HDF5 strings come back as bytes (fixed length) or str (variable)."""
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    return str(value)


def find_h5(outdir, name):
    if name is not None:
        path = outdir / name
        if not path.is_file():
            sys.exit(f"plot_run: no such H5MD file: {path}")
        return path
    # the run's checkpoint (checkpoint.h5) is not a trajectory; the H5MD file
    # is trajectory.h5 unless the run named it otherwise
    if (outdir / "trajectory.h5").is_file():
        return outdir / "trajectory.h5"
    found = sorted(p for p in outdir.glob("*.h5") if p.name != "checkpoint.h5")
    if not found:
        sys.exit(f"plot_run: no *.h5 file in {outdir}")
    if len(found) > 1:
        names = ", ".join(p.name for p in found)
        sys.exit(f"plot_run: several .h5 files in {outdir} ({names}); choose one with --h5")
    return found[0]


def open_h5(path):
    # Without locking=False a file that a run still has open cannot be read.
    try:
        return h5py.File(path, "r", locking=False)
    except TypeError:  # h5py < 3.5 has no locking argument
        return h5py.File(path, "r")


def scene_name(f, fallback):
    scene = f.get("parameters/scene")
    if scene is not None and "scene_name" in scene.attrs:
        name = text(scene.attrs["scene_name"])
        if name:
            return name
    return fallback


def read_observables(f):
    """[(name, unit, time, value)] for every /observables/<name> series."""
    series = []
    group = f.get("observables")
    if group is None:
        return series
    for name, obs in group.items():
        if not isinstance(obs, h5py.Group) or "value" not in obs or "time" not in obs:
            continue
        value = obs["value"][()]
        time = obs["time"][()]
        count = min(len(value), len(time))  # a killed run may leave them unequal
        unit = text(obs["value"].attrs.get("unit", ""))
        series.append((name, unit, time[:count], value[:count]))
    return series


def label(name, unit):
    return f"{name} [{unit}]" if unit else name


def plot_energy(f, title, path, stages):
    series = read_observables(f)
    if not series:
        print("plot_run: no /observables in the file; energy_history.png not written",
              file=sys.stderr)
        return None
    energies = [s for s in series if s[1] == "eV"]
    panels = ([("energies", energies)] if len(energies) > 1 else []) + [
        (s[0], [s]) for s in series]
    ncols = 2 if len(panels) > 3 else 1
    nrows = -(-len(panels) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.5 * ncols, 2.6 * nrows + 0.6),
                             sharex=True, squeeze=False)
    for ax, (panel, members) in zip(axes.flat, panels):
        for name, unit, time, value in members:
            ax.plot(time, value, marker="." if len(time) < 50 else None, label=name)
        if len(members) > 1:
            ax.set_ylabel("energy [eV]")
            ax.legend(fontsize="small")
            # Energies of very different size: symlog keeps each one visible.
            magnitudes = [np.nanmax(np.abs(m[3])) for m in members if len(m[3])]
            positive = [m for m in magnitudes if m > 0]
            if positive and max(positive) / min(positive) > 1e3:
                ax.set_yscale("symlog", linthresh=min(positive))
        else:
            ax.set_ylabel(label(members[0][0], members[0][1]))
        ax.set_title(panel, fontsize="medium")
        ax.grid(alpha=0.3)
        for st in (stages[1:] if len(stages) <= 50 else []):  # stage boundaries (not for a protocol of hundreds)
            ax.axvline(st["start_time_ps"], color="0.5", lw=0.8, ls="--")
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("time [ps]")
        ax.xaxis.set_tick_params(labelbottom=True)
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def view_basis(points):
    """Two in-plane unit vectors spanning the directions of largest spread.

    Each is signed so its largest component is positive, so a view down a
    Cartesian axis gets plain Cartesian axes."""
    centred = points - points.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    basis = []
    for v in vt[:2]:
        basis.append(v if v[np.argmax(np.abs(v))] > 0 else -v)
    return np.array(basis)


def direction(v):
    # Rounded first so that tiny negative components do not print as -0.00.
    return "(" + ", ".join(f"{c:.2f}" for c in np.round(v, 2) + 0.0) + ")"


def draw_frame(ax, xy_nm, radius_nm, tube_radius_nm):
    def circles(r, **style):
        d = 2 * r
        return EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=xy_nm,
                                 offset_transform=ax.transData, **style)

    ax.add_collection(circles(radius_nm, facecolor="tab:blue", alpha=0.15, edgecolor="none"))
    ax.add_collection(circles(tube_radius_nm, facecolor="gold", edgecolor="darkgoldenrod",
                              linewidth=0.3))
    ax.set_aspect("equal")


def plot_configuration(f, title, path, stages):
    position = f.get(f"{PARTICLES}/position")
    if position is None or position["value"].shape[0] == 0:
        print("plot_run: no frames in the file; configuration.png not written", file=sys.stderr)
        return None
    steps = position["step"][()]
    times = position["time"][()]
    last = min(position["value"].shape[0], len(steps), len(times)) - 1
    shown = [("initial", 0)]
    # With a staged protocol, also the state each later stage starts from
    # (for the ring: the directly bent loop, the top panel of the paper's Fig. 2).
    starts = []
    for st in stages[1:]:
        at = np.flatnonzero(steps[:last + 1] == st["first_step"])
        if len(at) and 0 < at[0] < last:
            starts.append((f"start of stage '{st['name']}'", int(at[0])))
    # a protocol of many stages: a few of their starts, evenly spread
    if len(starts) > MAX_STAGE_PANELS:
        pick = np.linspace(0, len(starts) - 1, MAX_STAGE_PANELS).round().astype(int)
        starts = [starts[i] for i in pick]
    shown += starts
    shown.append(("final", last))
    xyz = {k: position["value"][k] for _, k in shown}
    radius = f[f"{PARTICLES}/radius"][()] / 10.0
    tube_radius = f[f"{PARTICLES}/tube_radius"][()] / 10.0

    # One view for both frames, fitted to both, so that they can be compared.
    both = np.concatenate(list(xyz.values()))
    basis = view_basis(both[np.all(np.isfinite(both), axis=1)])
    xy = {k: (p @ basis.T) / 10.0 for k, p in xyz.items()}
    flat = np.concatenate(list(xy.values()))
    reach = np.nanmax(radius)
    lo = np.nanmin(flat, axis=0) - reach
    hi = np.nanmax(flat, axis=0) + reach

    # Panels shaped like the data, so that a long thin system is not a strip.
    width = 9.0
    height = float(np.clip(width * (hi[1] - lo[1]) / (hi[0] - lo[0]), 1.2, 7.0))
    fig, axes = plt.subplots(len(shown), 1, figsize=(width + 1.2, len(shown) * height + 1.8),
                             layout="constrained", squeeze=False)
    axes = axes[:, 0]
    for ax, (which, k) in zip(axes, shown):
        draw_frame(ax, xy[k], radius, tube_radius)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_title(f"{which}: step {steps[k]}, t = {times[k]:g} ps", fontsize="medium")
        ax.set_xlabel(f"along {direction(basis[0])} [nm]")
        ax.set_ylabel(f"along {direction(basis[1])} [nm]")
    fig.suptitle(title)
    save_figure(fig, path, dpi=150)
    plt.close(fig)
    return path


def plot_force_strain(f, title, path, fracture):
    """Force along the tube at its last element against the tube's strain
    (first to last element), for a fracture scene; the breaks marked."""
    position = f.get(f"{PARTICLES}/position")
    force = f.get(f"{PARTICLES}/force")
    if position is None or force is None or position["value"].shape[0] < 2:
        print("plot_run: too few frames with forces; force_strain.png not written", file=sys.stderr)
        return None
    x = position["value"][()]
    fo = force["value"][()]
    steps = position["step"][()]
    frames = min(len(x), len(fo), len(steps))
    tube = f[f"{PARTICLES}/species"][()] if f"{PARTICLES}/species" in f else None
    last = len(x[0]) - 1 if tube is None else int(np.flatnonzero(tube == tube[0])[-1])
    axis0 = x[0, last] - x[0, 0]
    length0 = float(np.linalg.norm(axis0))
    strain, pull = [], []
    for k in range(frames):
        d = x[k, last] - x[k, 0]
        u = d / np.linalg.norm(d)
        strain.append(np.linalg.norm(d) / length0 - 1.0)
        pull.append(-float(fo[k, last] @ u))  # the bond holds the pulled end back
    nN = 1.602176634  # 1 eV/A in nN
    fig, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
    ax.plot(np.array(strain) * 100, np.array(pull) * nN, ".-", ms=3)
    for b in fracture.get("breaks", [])[:20]:
        at = np.flatnonzero(steps[:frames] >= b["step"])
        if len(at):
            ax.axvline(strain[at[0]] * 100, color="C3", lw=0.8, ls="--")
    n = fracture.get("broken_bonds", 0)
    ax.set_xlabel("strain of the tube (first to last element) [%]")
    ax.set_ylabel("force on the pulled end along the tube [nN]")
    ax.set_title(f"{title}: {n} bond{'s' if n != 1 else ''} broken (dashed: first frame after a break)",
                 fontsize="medium")
    save_figure(fig, path, dpi=150)
    plt.close(fig)
    return path


def plot_moment_curvature(title, path, bending):
    """The moment on the tube's end against its curvature (analysis "bending"),
    with the bending law's curve: EI kappa, and past kappa_c the reduced slope."""
    kappa = np.array(bending.get("curvature_per_nm", []), dtype=float)
    moment = np.array(bending.get("moment_eV", []), dtype=float)
    if len(kappa) < 2:
        print("plot_run: too few bending samples; moment_curvature.png not written", file=sys.stderr)
        return None
    ei = float(bending["bending_stiffness_eV_A"]) * 0.1  # eV nm
    kc = float(bending.get("critical_curvature_per_nm", 0))
    r = float(bending.get("stiffness_ratio", 1))
    k = np.linspace(0, max(kappa.max(), 1e-12) * 1.05, 200)
    linear = ei * k
    law = np.where(k <= kc, linear, ei * (kc + r * (k - kc))) if bending.get("rippling") else linear
    fig, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
    ax.plot(k, linear, color="0.6", lw=1, ls="--", label="linear: EI kappa")
    if bending.get("rippling"):
        ax.plot(k, law, color="C1", lw=1.5, label=f"rippling law: kappa_c {kc:g} 1/nm, {r:g} EI past it")
        ax.axvline(kc, color="C1", lw=0.6, ls=":")
    ax.plot(kappa, moment, ".", ms=3, color="C0", label="run: end moment against mean curvature")
    ax.set_xlabel("curvature [1/nm]")
    ax.set_ylabel("end moment [eV]")
    ax.set_title(f"{title}: moment-curvature", fontsize="medium")
    ax.legend(fontsize="small")
    save_figure(fig, path, dpi=150)
    plt.close(fig)
    return path


def plot_stress_strain(title, path, tension):
    """Stress along the strained axis against the box's strain (deform_box),
    with the fitted modulus and the strength."""
    strain = np.array(tension.get("strain", []), dtype=float)
    stress = np.array(tension.get("stress_GPa", []), dtype=float)
    if len(strain) < 2:
        print("plot_run: too few tension samples; stress_strain.png not written", file=sys.stderr)
        return None
    a = tension.get("axis", "x")
    # GPa for stiff systems (a film of spanning tubes), MPa for soft ones (sliding tubes)
    unit, k = ("GPa", 1.0) if np.nanmax(np.abs(stress)) >= 1.0 else ("MPa", 1000.0)
    fig, ax = plt.subplots(figsize=(7, 4.5), layout="constrained")
    ax.plot(strain * 100, stress * k, ".-", ms=3, label="run")
    if "modulus_GPa" in tension:
        e = np.linspace(0, float(tension["modulus_fit_max_strain"]) * 2, 10)
        ax.plot(e * 100, float(tension["modulus_GPa"]) * e * k, "--", color="C1",
                label=f"modulus {float(tension['modulus_GPa']) * k:.4g} {unit} (fit to "
                      f"{float(tension['modulus_fit_max_strain']) * 100:.2g}% strain)")
    if "strength_GPa" in tension:
        ax.plot([float(tension["strain_at_strength"]) * 100], [float(tension["strength_GPa"]) * k], "v",
                color="C3", label=f"strength {float(tension['strength_GPa']) * k:.4g} {unit}")
    ax.axhline(0, color="0.7", lw=0.6)
    ax.set_xlabel(f"strain of the box along {a} [%]")
    ax.set_ylabel(f"stress {a}{a} [{unit}] (tension positive)")
    ax.set_title(f"{title}: stress-strain", fontsize="medium")
    ax.legend(fontsize="small")
    save_figure(fig, path, dpi=150)
    plt.close(fig)
    return path


def plot_bundle_series(title, path, bundles):
    """The bundle statistics over time (scene.analysis = "bundles")."""
    t = np.array(bundles.get("time_ps", []), dtype=float)
    if len(t) < 2:
        print("plot_run: too few bundle samples; bundles.png not written", file=sys.stderr)
        return None
    series = [("bundle_count", "bundles"), ("mean_tubes_per_bundle", "tubes per bundle"),
              ("fraction_in_bundles", "fraction of tubes in bundles"), ("largest_bundle", "tubes in the largest")]
    fig, axes = plt.subplots(len(series), 1, figsize=(7, 7.5), sharex=True, layout="constrained")
    for ax, (key, name) in zip(axes, series):
        ax.plot(t, np.array(bundles.get(key, []), dtype=float), ".-", ms=3)
        ax.set_ylabel(name, fontsize="small")
    axes[-1].set_xlabel("time [ps]")
    fig.suptitle(f"{title}: bundles (contact {float(bundles['contact_distance_A']):.3g} A, "
                 f"min fraction {float(bundles['min_fraction']):.2g})", fontsize="medium")
    save_figure(fig, path, dpi=150)
    plt.close(fig)
    return path


def plot_network(f, title, path, bundles):
    """The last frame's elements, viewed down the axis of least spread,
    coloured by the bundle of their tube (single tubes grey)."""
    position = f.get(f"{PARTICLES}/position")
    final = bundles.get("final")
    if position is None or position["value"].shape[0] == 0 or final is None:
        print("plot_run: no frame or no final bundles; network.png not written", file=sys.stderr)
        return None
    xyz = position["value"][position["value"].shape[0] - 1]
    tube = f[f"{PARTICLES}/species"][()]
    of_tube = np.array(final["bundle_of_tube"], dtype=int)
    bundle = of_tube[tube]
    ok = np.all(np.isfinite(xyz), axis=1)
    basis = view_basis(xyz[ok])
    xy = (xyz @ basis.T) / 10.0
    fig, ax = plt.subplots(figsize=(8, 8), layout="constrained")
    single = bundle < 0
    ax.scatter(xy[single, 0], xy[single, 1], s=1.0, color="0.75", linewidths=0, label="single tubes")
    cmap = plt.get_cmap("tab20")
    ax.scatter(xy[~single, 0], xy[~single, 1], s=1.5, c=[cmap(b % 20) for b in bundle[~single]], linewidths=0)
    ax.set_aspect("equal")
    ax.set_xlabel(f"along {direction(basis[0])} [nm]")
    ax.set_ylabel(f"along {direction(basis[1])} [nm]")
    ax.set_title(f"{title}: {final['bundles']} bundles, {100 * float(final['fraction_in_bundles']):.0f}% of "
                 f"{bundles['tubes']} tubes in bundles (largest {final['largest']})", fontsize="medium")
    ax.legend(fontsize="small", loc="upper right", markerscale=8)
    save_figure(fig, path, dpi=150)
    plt.close(fig)
    return path


def read_record(outdir):
    try:
        with open(outdir / "run.json") as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return {}


def read_stages(outdir):
    """Stages of the run from run.json (first_step, start_time_ps), if any."""
    try:
        with open(outdir / "run.json") as fh:
            stages = json.load(fh).get("stages", [])
        return [st for st in stages if "first_step" in st and "start_time_ps" in st]
    except (OSError, ValueError):
        return []


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("outdir", type=pathlib.Path, help="run output directory")
    parser.add_argument("--h5", help="H5MD file name inside OUTDIR (default: trajectory.h5, else the only *.h5 besides checkpoint.h5)")
    args = parser.parse_args()
    if not args.outdir.is_dir():
        sys.exit(f"plot_run: no such directory: {args.outdir}")
    h5_path = find_h5(args.outdir, args.h5)
    try:
        f = open_h5(h5_path)
    except OSError as e:
        sys.exit(f"plot_run: cannot open {h5_path}: {e}")
    with f:
        title = scene_name(f, h5_path.stem)
        stages = read_stages(args.outdir)
        written = [plot_energy(f, title, args.outdir / "energy_history.png", stages),
                   plot_configuration(f, title, args.outdir / "configuration.png", stages)]
        record = read_record(args.outdir)
        fracture = record.get("fracture")
        if fracture is not None:
            written.append(plot_force_strain(f, title, args.outdir / "force_strain.png", fracture))
        if record.get("tension") is not None:
            written.append(plot_stress_strain(title, args.outdir / "stress_strain.png", record["tension"]))
        analysis = record.get("analysis") or {}
        if analysis.get("type") == "bending":
            written.append(plot_moment_curvature(title, args.outdir / "moment_curvature.png", analysis))
        if analysis.get("type") == "bundles":
            written.append(plot_bundle_series(title, args.outdir / "bundles.png", analysis))
            written.append(plot_network(f, title, args.outdir / "network.png", analysis))
    written = [p for p in written if p is not None]
    for p in written:
        print(p)
    return 0 if written else 1


if __name__ == "__main__":
    sys.exit(main())
