"""The observables of the accuracy study: the runs each needs, what is measured
from their run records, the analytic value, and the error measures.

Every observable returns plain numbers; errors are dimensionless (relative,
or relative to a natural scale where the value itself can be zero) so that
they can share a table and a Pareto picture.

Sizes come from `cfg` (quick or full mode, see accuracy.py).
"""
import math

import analytic
import scenes


class Run:
    """One `cntdem run`: a scene (dict) under a name; `timed` runs stages by simulated time."""

    def __init__(self, name, scene, timed=False):
        self.name, self.scene, self.timed = name, scene, timed


def _rel(a, b):
    return abs(a - b) / abs(b) if b else float("nan")


class VdwCurve:
    """Fig. 3 in the simulation: the vdW energy per length of two parallel fixed
    tubes vs D, for the three radii, from E(long) - E(short) (end effects cancel)."""
    id = "vdw_curve"
    title = "V(D), 3 radii"
    unit = "eV/A"
    ignore = ("time.", "relax.", "bonds.", "vdw.skin", "stage.")
    cost = 1

    # (label, walls or None for the paper preset, radius A)
    RADII = [("r=3.39", ((5, 5),), analytic.armchair_radius(5)),
             ("r=6.78", ((10, 10),), analytic.armchair_radius(10)),
             ("r=10.17", None, 10.17)]

    def __init__(self, cfg):
        self.cfg = cfg
        self.radii = [x for x in self.RADII if x[0] in cfg["vdw_radii"]]
        self._analytic = None

    def grid(self, r):
        # from the well (the Eq. (2) minimum, wall gap ~3.56 A) out to the cutoff (D = 3):
        # the attractive branch that adhesion and sliding feel. The repulsive wall is left
        # out: there Eq. (1)'s Taylor step overestimates the steep repulsion by design,
        # and the spacing observable measures its effect.
        lo, hi, n = 3.56 / r, 2.9, self.cfg["vdw_points"]
        return [lo * (hi / lo) ** (k / (n - 1)) for k in range(n)]

    def runs(self):
        out = []
        for label, walls, r in self.radii:
            for k, D in enumerate(self.grid(r)):
                L = r * (D + 2)
                for tag, length in (("short", self.cfg["pair_short_A"]), ("long", self.cfg["pair_long_A"])):
                    out.append(Run(f"{label}_D{k}_{tag}", scenes.static_pair(length, length, L, 0.0, walls)))
        return out

    def measure(self, rec):
        curves = {}
        for label, walls, r in self.radii:
            pts = []
            for k, D in enumerate(self.grid(r)):
                a, b = rec[f"{label}_D{k}_short"], rec[f"{label}_D{k}_long"]
                na, nb = a["_elements"][0], b["_elements"][0]
                T = _spacing_of(a)
                e = (b["final"]["vdw_energy_eV"] - a["final"]["vdw_energy_eV"]) / ((nb - na) * T)
                pts.append([D, e])
            curves[label] = pts
        return {"curves": curves}

    def analytic(self):
        if self._analytic is None:
            self._analytic = {label: [[D, analytic.eq2_per_length(r, r * (D + 2), self.cfg["eq2_grid"])]
                                      for D in self.grid(r)] for label, _, r in self.radii}
        return {"curves": self._analytic}

    @staticmethod
    def _err(m, ref):
        worst = 0.0
        for label, pts in ref["curves"].items():
            depth = abs(min(v for _, v in pts))
            got = dict((round(D, 9), v) for D, v in m["curves"][label])
            for D, v in pts:
                worst = max(worst, abs(got[round(D, 9)] - v) / depth)
        return worst

    def error(self, m, ref):
        return self._err(m, ref)

    def summary(self, m):
        # the value shown in tables: the energy per length at the well of the paper tube
        pts = m["curves"].get("r=10.17") or list(m["curves"].values())[-1]
        return min(v for _, v in pts)

    error_note = "max |V - V_ref| / |min V_ref| over D and radii"


def _spacing_of(rec):
    return rec["_spacing_A"]  # element spacing T of the run (added by the driver from the scene)


class Adhesion:
    """Two free parallel tubes relaxed from 30 A: adhesion energy per length
    (E_pot(long) - E_pot(short)) / (length difference) and spacing (long pair)."""
    id = "adhesion"
    title = "two tubes"
    unit = "eV/A, A"
    ignore = ()
    cost = 2

    def __init__(self, cfg):
        self.cfg = cfg
        self._analytic = None

    def runs(self):
        return [Run("short", scenes.two_tubes(self.cfg["pair_short_A"])),
                Run("long", scenes.two_tubes(self.cfg["pair_long_A"]))]

    def measure(self, rec):
        a, b = rec["short"], rec["long"]
        # a run record holds the energies of the effects that ran
        ea = a["final"].get("bond_energy_eV", 0.0) + a["final"]["vdw_energy_eV"]
        eb = b["final"].get("bond_energy_eV", 0.0) + b["final"]["vdw_energy_eV"]
        T = _spacing_of(a)
        return {"energy_per_length": (eb - ea) / ((b["_elements"][0] - a["_elements"][0]) * T),
                "spacing": b["analysis"]["mean_spacing_A"],
                "converged": all(r["stages"][-1]["ended_by"] == "until_max_force" for r in (a, b))}

    def analytic(self):
        if self._analytic is None:
            L, e = analytic.eq2_minimum(10.17, n=self.cfg["eq2_grid"])
            self._analytic = {"energy_per_length": e, "spacing": L}
        return self._analytic

    def error(self, m, ref):
        return max(_rel(m["energy_per_length"], ref["energy_per_length"]), _rel(m["spacing"], ref["spacing"]))

    def summary(self, m):
        return m["energy_per_length"]

    error_note = "max of the relative errors of adhesion energy per length and spacing"


class Sliding:
    """Energy of a short tube on a long one vs axial offset s in [0, T/2] (the
    corrugation period is the element spacing T), fixed at the Eq. (1) spacing:
    barrier = (max - min) / length of the short tube. Continuum value: 0."""
    id = "sliding"
    title = "sliding barrier"
    unit = "eV/A"
    ignore = ("time.", "relax.", "bonds.", "vdw.skin", "stage.")
    cost = 1
    L0 = 23.919  # A, Eq. (1) equilibrium of the paper tube

    def __init__(self, cfg):
        self.cfg = cfg

    def runs(self):
        # offsets as fractions of T: the scene resolves T per coarse-graining level
        n = self.cfg["slide_points"]
        return [Run(f"s{k}", scenes.static_pair(self.cfg["slide_long_A"], self.cfg["slide_short_A"], self.L0,
                                                 offset_T=0.5 * k / (n - 1))) for k in range(n)]

    def measure(self, rec):
        n = self.cfg["slide_points"]
        e = [rec[f"s{k}"]["final"]["vdw_energy_eV"] for k in range(n)]
        T = _spacing_of(rec["s0"])
        nb = rec["s0"]["_elements"][1]
        return {"barrier_per_length": (max(e) - min(e)) / (nb * T), "energies": e,
                "adhesion_per_length": min(e) / (nb * T)}

    def analytic(self):
        return {"barrier_per_length": 0.0}

    def error(self, m, ref):
        # relative to the adhesion energy per length: a barrier is small or zero
        return abs(m["barrier_per_length"] - ref["barrier_per_length"]) / abs(m.get("adhesion_per_length") or 0.27)

    def summary(self, m):
        return m["barrier_per_length"]

    error_note = "|barrier - barrier_ref| / |adhesion energy per length|"


class Cantilever:
    id = "cantilever"
    title = "cantilever deflection"
    unit = "A"
    ignore = ("vdw.",)
    cost = 2

    def __init__(self, cfg):
        self.cfg = cfg

    def runs(self):
        return [Run("beam", scenes.cantilever(self.cfg["beam_A"]))]

    def measure(self, rec):
        a = rec["beam"]["analysis"]
        return {"deflection": a["transverse_displacement_A"],
                "euler_bernoulli": a["transverse_theory_euler_bernoulli_A"],
                "timoshenko": a["transverse_theory_timoshenko_A"],
                "converged": rec["beam"]["stages"][-1]["ended_by"] == "until_max_force"}

    def analytic(self):
        return None  # per run: the record carries the beam-theory values (same for every setting)

    def analytic_of(self, m):
        return {"deflection": m["timoshenko"]}

    def error(self, m, ref):
        return _rel(m["deflection"], ref["deflection"])

    def summary(self, m):
        return m["deflection"]

    error_note = "relative; analytic: Timoshenko F L^3/(3EI) + F L/(GA)"


class Vibration:
    id = "frequency"
    title = "1st bending frequency"
    unit = "1/ps"
    ignore = ("vdw.",)
    cost = 2

    def __init__(self, cfg):
        self.cfg = cfg

    def runs(self):
        return [Run("swing", scenes.vibration(self.cfg["beam_A"], self.cfg["swing_ps"], self.cfg["sample_ps"]),
                    timed=True)]

    def measure(self, rec):
        a = rec["swing"]["analysis"]
        if not a.get("ok"):
            raise RuntimeError("vibration fit failed: " + a.get("why", "?"))
        L, EI, GA, mu = a["length_A"], a["bending_stiffness_eV_A"], a["shear_stiffness_eV_per_A"], \
            a["mass_per_length_amu_per_A"]
        return {"frequency": a["frequency_per_ps"], "euler_bernoulli": a["euler_bernoulli_frequency_per_ps"],
                "timoshenko": analytic.timoshenko_cantilever_frequency(L, EI, GA, mu,
                                                                       mu * analytic.hollow_rotary_radius2()),
                "model_continuum": analytic.timoshenko_cantilever_frequency(L, EI, GA, mu,
                                                                            a["rotary_inertia_per_length_amu_A"]),
                "fit_rms_relative": a["fit_rms_relative"], "periods": a["periods_recorded"]}

    def analytic(self):
        return None

    def analytic_of(self, m):
        return {"frequency": m["euler_bernoulli"]}

    def error(self, m, ref):
        return _rel(m["frequency"], ref["frequency"])

    def summary(self, m):
        return m["frequency"]

    error_note = "relative; analytic: Euler-Bernoulli cantilever"


class Ring:
    id = "ring"
    title = "ring radius, overlap"
    unit = "nm"
    ignore = ()
    cost = 100

    def __init__(self, cfg):
        self.cfg = cfg

    def runs(self):
        c = self.cfg
        return [Run("ring", scenes.ring(c["ring_A"], c["ring_bend_ps"], c["ring_slide_ps"], c["ring_settle_ps"],
                                        cells=c.get("ring_cells")), timed=True)]

    def measure(self, rec):
        a = rec["ring"]["analysis"]
        # a setting that does not make a ring has no radius (analysis "applies": false)
        nan = float("nan")
        return {"radius": a.get("radius_nm", nan), "overlap": a.get("overlap_length_nm", nan), "closed": a["closed"],
                "contact_elements": a.get("contact_elements", 0)}

    def analytic(self):
        return None  # no closed form: errors only against the reference

    def analytic_of(self, m):
        return None

    def error(self, m, ref):
        return max(_rel(m["radius"], ref["radius"]), _rel(m["overlap"], ref["overlap"]))

    def summary(self, m):
        return m["radius"]

    error_note = "max of the relative differences of radius and overlap"


class Film:
    """A generated film (configs/film.toml) relaxed for a fixed simulated time: the cost of each
    setting at scale (the ring is one tube; a film has ~50 vdW neighbours per element) and the
    potential energy per element it reaches. The energy is a dynamical quantity (a damped
    relaxation from the generated layout, same simulated time), so its error mixes the model's
    with the trajectory's; the cost is the point."""
    id = "film"
    title = "film, cost at scale"
    unit = "eV/element"
    ignore = ("tube.",)  # a generated film has no [[tube]] entries
    cost = 20

    def __init__(self, cfg):
        self.cfg = cfg

    def runs(self):
        return [Run("film", scenes.film(self.cfg["film_elements"], self.cfg["film_ps"]), timed=True)]

    def measure(self, rec):
        r = rec["film"]
        f = r["final"]
        return {"potential_per_element": (f.get("bond_energy_eV", 0.0) + f["vdw_energy_eV"]) / r["elements"],
                "elements": r["elements"], "steps": r["steps"], "dt_fs": r["dt_ps"] * 1e3,
                "step_s": r["loop_time_s"] / max(r["steps"], 1),
                "element_steps_per_s": r["element_steps_per_s"]}

    def analytic(self):
        return None

    def analytic_of(self, m):
        return None

    def error(self, m, ref):
        return _rel(m["potential_per_element"], ref["potential_per_element"])

    def summary(self, m):
        return m["potential_per_element"]

    error_note = ("relative difference of the potential energy per element after the same simulated time "
                  "(dynamical: model and trajectory); the time is the point")


ALL = [VdwCurve, Adhesion, Sliding, Cantilever, Vibration, Ring, Film]
