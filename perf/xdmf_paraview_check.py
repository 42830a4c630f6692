#!/usr/bin/env pvpython
"""Checks that ParaView's "XDMF Reader" (the XDMF 2 reader, vtkXdmfReader)
reads the trajectory.xdmf sidecar of a cntdem run exactly as the H5MD file
trajectory.h5 beside it holds it.

Run it with ParaView's Python (Debian: apt-get install --no-install-recommends
paraview python3-paraview python3-h5py; no display is needed):

    pvpython perf/xdmf_paraview_check.py OUT_DIR [--quick] [--partial K]
                                         [--allow-unflushed] [--no-xdmf3] [--tol X]

For the sidecar as written (OUT_DIR/trajectory.xdmf) it checks, with the
XDMF Reader:
  * the number of time steps equals the frames in the .h5 (first dimension of
    /particles/tubes/position/value; --allow-unflushed, for a killed run:
    at least half of them), and the time values equal position/time;
  * every time step (--quick: the first and the last) has one point and one
    cell per element, and its point coordinates equal that frame's positions
    in the .h5 (max abs difference, must be 0; --tol to relax);
  * the point arrays radius, tube_radius, tube, id (one component), velocity
    and axis (three) exist with one tuple per element and equal the .h5 data
    (species for 'tube'; velocity and axis of the same frame).
Then the same on an older sidecar, as one left by a killed run: cntdem
rewrites the sidecar when its frame count doubles, so between rewrites it
lists only the first K frames and names K as the frame count in every
hyperslab's source Dimensions while the dataset has more. The check writes
such a file into a temporary folder (default K: the largest power of two
below the frame count; --partial K to choose) and requires the reader to
open it with K time steps that match the first K frames.
For the record (not part of the verdict) it also reports what the Xdmf3
readers (Xdmf3ReaderS, Xdmf3ReaderT) return for the full sidecar.

The last line is the verdict with the ParaView version. Exit status: 0 when
everything matches, 1 on any mismatch, 2 when it cannot run (missing files,
h5py, or a remote server connection).
"""
import argparse
import math
import os
import re
import shutil
import sys
import tempfile

import numpy as np

try:
    import h5py
except ImportError:
    print("xdmf_paraview_check: needs h5py in ParaView's Python "
          "(Debian: apt-get install python3-h5py)", file=sys.stderr)
    sys.exit(2)

import paraview.simple as ps
from paraview import servermanager as sm
from vtkmodules.util.numpy_support import vtk_to_numpy

GROUP = "/particles/tubes/"
# Point array -> (components, dataset under GROUP, time-dependent)
ARRAYS = {
    "radius": (1, "radius", False),
    "tube_radius": (1, "tube_radius", False),
    "tube": (1, "species", False),
    "id": (1, "id", False),
    "velocity": (3, "velocity/value", True),
    "axis": (3, "axis/value", True),
}


def paraview_version():
    v = sm.vtkSMProxyManager.GetParaViewSourceVersion()
    return v.replace("paraview version", "").strip() or ".".join(map(str, ps.GetParaViewVersion()))


class H5:
    def __init__(self, path):
        self.f = h5py.File(path, "r")
        pos = self.f[GROUP + "position/value"]
        self.frames, self.n = int(pos.shape[0]), int(pos.shape[1])
        t = self.f.get(GROUP + "position/time")
        self.times = np.asarray(t[...], dtype=float) if t is not None else None

    def frame(self, name, i):
        return np.asarray(self.f[GROUP + name][i])

    def fixed(self, name):
        return np.asarray(self.f[GROUP + name][...])


def leaf(obj):
    """The single dataset of a reader output (composite outputs flattened)."""
    if obj is None:
        return None, "no output"
    if not obj.IsA("vtkCompositeDataSet"):
        return obj, None
    it = obj.NewIterator()
    it.InitTraversal()
    leaves = []
    while not it.IsDoneWithTraversal():
        leaves.append(it.GetCurrentDataObject())
        it.GoToNextItem()
    if len(leaves) != 1:
        return None, "%s with %d leaf datasets" % (obj.GetClassName(), len(leaves))
    return leaves[0], None


def make_reader(kind, xdmf):
    if kind == "XDMFReader":
        return ps.XDMFReader(FileNames=[xdmf])
    return getattr(ps, kind)(FileName=[xdmf])


def output_at(reader, t):
    reader.UpdatePipeline(time=t)
    return leaf(reader.GetClientSideObject().GetOutputDataObject(0))


def maxdiff(a, b):
    a = np.asarray(a, dtype=float).reshape(-1)
    b = np.asarray(b, dtype=float).reshape(-1)
    if a.size == 0 and b.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b)))


def check(kind, xdmf, h5, frames, quick, tol, at_least=None):
    """Reads xdmf with reader `kind`; expects `frames` time steps (with
    at_least: from at_least to frames) matching the first frames of h5.
    Returns (list of problems, summary)."""
    problems = []
    reader = make_reader(kind, xdmf)
    try:
        reader.UpdatePipelineInformation()
        raw = reader.TimestepValues
        times = [float(raw)] if isinstance(raw, (int, float)) else list(raw or [])
        summary = {"steps": len(times)}
        lo = frames if at_least is None else at_least
        if not lo <= len(times) <= frames:
            problems.append("%d time steps, expected %s" % (
                len(times), frames if lo == frames else "%d to %d" % (lo, frames)))
        m = min(len(times), frames)
        if h5.times is not None and m > 0:
            dt = maxdiff(times[:m], h5.times[:m])
            scale = max(1.0, float(np.max(np.abs(h5.times[:m]))))
            if dt > 1e-12 * scale:
                problems.append("time values differ from position/time by %g" % dt)
        if not times:
            summary.update(points=0, dx=None, arrays=[])
            return problems, summary
        steps = range(min(len(times), frames))
        if quick:
            steps = sorted({0, len(steps) - 1})
        fixed = {a: h5.fixed(d) for a, (c, d, dep) in ARRAYS.items() if not dep}
        dx_all, dx_last, npoints, found = None, None, None, None
        for i in steps:
            ds, why = output_at(reader, times[i])
            if ds is None:
                problems.append("step %d: %s" % (i, why))
                continue
            npoints = ds.GetNumberOfPoints()
            found = sorted(ds.GetPointData().GetArrayName(j)
                           for j in range(ds.GetPointData().GetNumberOfArrays()))
            if npoints != h5.n:
                problems.append("step %d: %d points, expected %d" % (i, npoints, h5.n))
                continue
            if ds.GetNumberOfCells() != h5.n:
                problems.append("step %d: %d cells, expected %d" % (i, ds.GetNumberOfCells(), h5.n))
            dx = maxdiff(vtk_to_numpy(ds.GetPoints().GetData()), h5.frame("position/value", i))
            dx_all = dx if dx_all is None else max(dx_all, dx)
            if i == steps[-1]:
                dx_last = dx
            if dx > tol:
                problems.append("step %d: coordinates differ by %g" % (i, dx))
            for name, (comp, dset, dep) in ARRAYS.items():
                arr = ds.GetPointData().GetArray(name)
                if arr is None:
                    problems.append("step %d: no point array '%s'" % (i, name))
                    continue
                if arr.GetNumberOfTuples() != h5.n or arr.GetNumberOfComponents() != comp:
                    problems.append("step %d: '%s' is %dx%d, expected %dx%d" % (
                        i, name, arr.GetNumberOfTuples(), arr.GetNumberOfComponents(), h5.n, comp))
                    continue
                ref = h5.frame(dset, i) if dep else fixed[name]
                d = maxdiff(vtk_to_numpy(arr), ref)
                if d > tol:
                    problems.append("step %d: '%s' differs by %g" % (i, name, d))
        summary.update(points=npoints, dx=dx_last, dx_all=dx_all, arrays=found or [],
                       checked=len(steps))
        return problems, summary
    finally:
        ps.Delete(reader)


def partial_sidecar(xdmf, n, k, folder):
    """Writes folder/trajectory.xdmf as cntdem left it when it held k frames:
    the first k grids, k as the frame count of every hyperslab source.
    The .h5 it names is linked into folder."""
    text = open(xdmf).read()
    grids = list(re.finditer(r"      <Grid Name=.*?\n      </Grid>\n", text, re.S))
    if len(grids) < k:
        raise ValueError("sidecar lists %d grids, fewer than %d" % (len(grids), k))
    head, tail = text[:grids[0].start()], text[grids[-1].end():]
    body = "".join(g.group(0) for g in grids[:k])
    src_re = r'Dimensions="(\d+) %d 3" NumberType' % n
    counts = set(re.findall(src_re, body))
    if len(counts) != 1 or len(re.findall(src_re, body)) != 3 * k:
        raise ValueError("unexpected sidecar layout: hyperslab sources %s in the first %d grids"
                         % (sorted(counts), k))
    body = re.sub(src_re, 'Dimensions="%d %d 3" NumberType' % (k, n), body)
    for h5name in set(re.findall(r">([^<>:]+):%s" % re.escape(GROUP), body)):
        os.symlink(os.path.join(os.path.dirname(os.path.abspath(xdmf)), h5name),
                   os.path.join(folder, h5name))
    out = os.path.join(folder, os.path.basename(xdmf))
    with open(out, "w") as f:
        f.write(head + body + tail)
    return out


def fmt(s):
    dx = "-" if s.get("dx") is None else "%g" % s["dx"]
    arrays = ",".join(s.get("arrays", [])) or "none"
    return "%s steps, %s points, max|dx| last %s (all checked %s), arrays %s" % (
        s["steps"], s.get("points"), dx, "-" if s.get("dx_all") is None else "%g" % s["dx_all"],
        arrays)


def show(problems, most=8):
    for p in problems[:most]:
        print("    " + p)
    if len(problems) > most:
        print("    ... and %d more" % (len(problems) - most))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out_dir", help="cntdem run folder with trajectory.xdmf and trajectory.h5")
    ap.add_argument("--quick", action="store_true", help="check only the first and last step")
    ap.add_argument("--partial", type=int, default=None,
                    help="frames in the simulated older sidecar (default: largest power of 2 below the frame count; 0: skip)")
    ap.add_argument("--tol", type=float, default=0.0, help="allowed max abs difference (default 0)")
    ap.add_argument("--allow-unflushed", action="store_true",
                    help="accept a sidecar listing fewer frames than the .h5 (a killed run), "
                         "if at least half of them")
    ap.add_argument("--no-xdmf3", action="store_true", help="skip the Xdmf3 readers")
    a = ap.parse_args()

    version = paraview_version()
    xdmf = os.path.join(a.out_dir, "trajectory.xdmf")
    h5path = os.path.join(a.out_dir, "trajectory.h5")
    for p in (xdmf, h5path):
        if not os.path.isfile(p):
            print("xdmf_paraview_check: ERROR: no %s  (ParaView %s)" % (p, version))
            return 2
    if sm.ActiveConnection is not None and sm.ActiveConnection.IsRemote():
        print("xdmf_paraview_check: ERROR: needs a builtin session, not a remote server")
        return 2

    h5 = H5(h5path)
    print("%s: %d frames x %d elements in trajectory.h5" % (a.out_dir, h5.frames, h5.n))
    bad = []

    at_least = (h5.frames + 1) // 2 if a.allow_unflushed else None
    probs, s = check("XDMFReader", xdmf, h5, h5.frames, a.quick, a.tol, at_least)
    full_steps = s["steps"]
    print("  XDMF Reader, full sidecar: %s -> %s" % (fmt(s), "ok" if not probs else "MISMATCH"))
    show(probs)
    bad += ["full: " + p for p in probs]

    k = a.partial
    if k is None:
        k = 2 ** int(math.floor(math.log2(h5.frames - 1))) if h5.frames > 1 else 0
    k = min(k, h5.frames)
    partial_note = "partial: skipped"
    if k > 0:
        tmp = tempfile.mkdtemp(prefix="xdmf_partial_")
        try:
            px = partial_sidecar(xdmf, h5.n, k, tmp)
            probs, s = check("XDMFReader", px, h5, k, a.quick, a.tol)
            print("  XDMF Reader, older sidecar listing %d of %d frames: %s -> %s" % (
                k, h5.frames, fmt(s), "ok" if not probs else "MISMATCH"))
        except ValueError as e:
            probs = [str(e)]
            print("  XDMF Reader, older sidecar: cannot build it: %s" % e)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        show(probs)
        bad += ["partial %d/%d: %s" % (k, h5.frames, p) for p in probs]
        partial_note = "partial %d/%d %s" % (k, h5.frames, "ok" if not probs else "FAILED")

    if not a.no_xdmf3:
        for kind in ("Xdmf3ReaderS", "Xdmf3ReaderT"):
            probs, s = check(kind, xdmf, h5, h5.frames, True, a.tol)
            print("  (record) %s, full sidecar: %s -> %s" % (
                kind, fmt(s), "reads it" if not probs else "does not read it (%s)" % probs[0]))

    verdict = "PASS" if not bad else "FAIL"
    why = "" if not bad else "  (" + "; ".join(bad[:3]) + (" ..." if len(bad) > 3 else "") + ")"
    print("xdmf_paraview_check: %s  ParaView %s  XDMF Reader %s: %d/%d steps, %d elements, %s%s"
          % (verdict, version, a.out_dir, full_steps, h5.frames, h5.n, partial_note, why))
    h5.f.close()
    return 0 if not bad else 1


if __name__ == "__main__":
    sys.exit(main())
