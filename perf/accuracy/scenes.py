"""Scene builders for the accuracy study, a TOML writer and the override rules.

A scene is a plain dict mirroring the scene file: tables ("scene", "bonds",
"vdw", "damping", "time", "output"), arrays of tables ("tube", "group",
"stage"; a stage may hold "damping" and a list "action"). Keys starting with
"_" are the study's own notes and are not written (e.g. a stage's "_role",
"_time_ps": the stage length in simulated time, turned into steps once the
time step is known).

Every length is physical (A): element counts follow from the element spacing
T of the coarse-graining level, so a knob that changes T keeps the geometry.
"""
import copy
import json
import math

PAPER_CELL = 5.06 / 2  # A, the paper preset's length per translational cell
# single walls (n,n): armchair period a = sqrt(3) a_cc = 2.4595 A per cell
ARMCHAIR_CELL = math.sqrt(3.0) * 1.42

EFFECT_OF_SECTION = {"bonds": "bonds", "vdw": "vdw"}
TABLES = ["scene", "generator", "bonds", "vdw", "damping", "time", "precision"]


def spacing(tube, cells):
    """Element spacing T (A) of a tube dict at `cells` cells per element."""
    return cells * (PAPER_CELL if tube.get("preset") == "paper-mwcnt" else ARMCHAIR_CELL)


# ----------------------------------------------------------------- TOML
def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


def _keys(d, indent=""):
    return "".join(f"{indent}{k} = {_value(v)}\n" for k, v in d.items()
                   if not k.startswith("_") and not isinstance(v, dict) and k != "action")


def to_toml(sc):
    out = []
    for name in ["scene"]:
        out.append(f"[{name}]\n" + _keys(sc[name]))
    # the study's baseline is the paper's model; each setting overrides its knobs
    # on top of it (a scene without [model] would start from "recommended")
    out.append("[model]\n" + _keys(sc.get("model") or {"preset": "paper"}))
    for t in sc.get("tube", []):
        out.append("[[tube]]\n" + _keys(t))
    for g in sc.get("group", []):
        out.append("[[group]]\n" + _keys(g))
    for name in TABLES[1:]:
        if name in sc and sc[name]:
            out.append(f"[{name}]\n" + _keys(sc[name]))
    for st in sc.get("stage", []):
        s = "[[stage]]\n" + _keys(st)
        if st.get("damping"):
            s += "  [stage.damping]\n" + _keys(st["damping"], "  ")
        for a in st.get("action", []):
            s += "  [[stage.action]]\n" + _keys(a, "  ")
        out.append(s)
    if sc.get("output"):
        out.append("[output]\n" + _keys(sc["output"]))
    return "\n".join(out)


# ----------------------------------------------------------------- overrides
def section_applies(sc, section):
    eff = EFFECT_OF_SECTION.get(section)
    return eff is None or eff in sc["scene"]["effects"]


def apply_overrides(sc, overrides, ignore=()):
    """Scene with the overrides applied, and the keys that applied to it.

    `ignore`: key prefixes this observable does not depend on (a static energy
    does not depend on the integrator); they are not applied."""
    sc = copy.deepcopy(sc)
    used = []
    for key, val in overrides.items():
        if key == "cli" or any(key.startswith(p) for p in ignore):
            continue
        section, _, leaf = key.partition(".")
        if section == "tube":
            for t in sc["tube"]:
                t[leaf] = val
        elif section in ("stage", "relax"):
            stages = [s for s in sc["stage"] if section == "stage" or s.get("_role") == "relax"]
            if not stages:
                continue
            for s in stages:
                s[leaf] = val
                if leaf == "method" and val != "dynamics":
                    s.pop("damping", None)  # a minimiser stage has no damping of its own
        elif section in TABLES or section == "output":
            if not section_applies(sc, section):
                continue
            sc.setdefault(section, {})[leaf] = val
        else:
            raise ValueError(f"override {key!r}: unknown section {section!r}")
        used.append(key)
    return sc, used


def cells_of(sc):
    return int(sc["tube"][0].get("cells_per_element", 2))


def resolve(sc, dt_ps=None):
    """Element counts from physical lengths, and stage steps from simulated time."""
    sc = copy.deepcopy(sc)
    for t in sc["tube"]:
        T = spacing(t, int(t.get("cells_per_element", 2)))
        if "_length_A" in t:
            t["elements"] = max(2, int(round(t["_length_A"] / T)) + (1 if t.get("_bonds_span") else 0))
        if t.get("_offset_T"):
            x = float(t["center"][0].split()[0]) + t["_offset_T"] * T
            t["center"] = [f"{x!r} A"] + t["center"][1:]
    for st in sc["stage"]:
        if "_time_ps" in st:
            if dt_ps is None:
                st["steps"] = 1
                st.pop("min_steps", None)
            else:
                st["steps"] = max(1, int(math.ceil(st["_time_ps"] / dt_ps)))
                if "_min_time_ps" in st:
                    st["min_steps"] = min(st["steps"], int(math.ceil(st["_min_time_ps"] / dt_ps)))
        if "_sample_ps" in st and dt_ps is not None:
            sc["output"]["thermo_every"] = max(1, int(round(st["_sample_ps"] / dt_ps)))
    if dt_ps is not None and "_thermo_lines" in sc["output"]:
        total = sum(st["steps"] for st in sc["stage"])
        sc["output"]["thermo_every"] = max(1, total // sc["output"]["_thermo_lines"])
    return sc


def probe(sc):
    """The scene cut to one step per stage: validates it and reports dt."""
    sc = resolve(sc, None)
    for st in sc["stage"]:
        st["steps"] = 1
        st.pop("min_steps", None)
        st.pop("until_max_force", None)
        # a kinematic drive squeezed into one step would tear the chain; dt does not depend on it
        st["action"] = [a for a in st.get("action", []) if a["type"] != "bend_loop"]
    return sc


# ----------------------------------------------------------------- scenes
def _base(name, effects, analysis="none"):
    return {"scene": {"name": name, "effects": list(effects), "analysis": analysis},
            "tube": [], "group": [], "stage": [],
            "output": {"h5md": False, "lammps_dump": False, "plots": False}}


def _tube(name, length_A, center=(0.0, 0.0, 0.0), walls=None, bonds_span=False):
    t = {"name": name}
    if walls:
        t["walls"] = [list(w) for w in walls]
    else:
        t["preset"] = "paper-mwcnt"
    t["_length_A"] = length_A
    t["_bonds_span"] = bonds_span  # length = (N-1) T (a beam) rather than N T
    t["center"] = [f"{c} A" for c in center]
    return t


def static_pair(length_a, length_b, L, offset=0.0, walls=None, offset_T=0.0):
    """Two parallel tubes, every element fixed; one step gives the vdW energy.
    Tube b sits at centre distance L, shifted along the axis by offset + offset_T * T."""
    sc = _base("static-pair", ["vdw"])
    sc["tube"] = [_tube("a", length_a, walls=walls), _tube("b", length_b, (offset, L, 0.0), walls=walls)]
    sc["tube"][1]["_offset_T"] = offset_T
    sc["group"] = [{"name": "all_a", "tube": "a", "elements": [0, -1]},
                   {"name": "all_b", "tube": "b", "elements": [0, -1]}]
    sc["stage"] = [{"name": "evaluate", "steps": 1,
                    "action": [{"type": "fix", "group": "all_a"}, {"type": "fix", "group": "all_b"}]}]
    return sc


def two_tubes(length_A, start_gap_A=30.0, tol="1e-6 eV/A"):
    """Two parallel free tubes released beyond the vdW minimum, relaxed."""
    sc = _base("two-tubes", ["bonds", "vdw", "local_damping"], "tube_pair")
    sc["tube"] = [_tube("a", length_A), _tube("b", length_A, (0.0, start_gap_A, 0.0))]
    sc["vdw"] = {"skin": "5 A"}
    sc["damping"] = {"local_alpha": 0.7}
    sc["stage"] = [{"name": "relax", "_role": "relax", "steps": 400000, "min_steps": 1000, "until_max_force": tol}]
    return sc


def film(elements, time_ps):
    """configs/film.toml (random in-plane tubes, 4 layers, periodic in x and y) relaxed for a
    simulated time: what the settings cost at scale, where the ring is one tube."""
    sc = _base("film", ["bonds", "vdw", "local_damping"])
    sc["generator"] = {"type": "film", "elements": int(elements), "seed": 1, "preset": "paper-mwcnt",
                       "tube_elements": 50, "layers": 4, "coverage": 0.25}
    sc["vdw"] = {"skin": "4 A"}  # as configs/film.toml: a relaxing film barely moves
    sc["damping"] = {"local_alpha": 0.7}
    sc["stage"] = [{"name": "relax", "_time_ps": time_ps}]
    sc["output"]["checkpoint"] = False
    return sc


def cantilever(length_A, force="0.05 eV/A", tol="1e-7 eV/A"):
    sc = _base("cantilever", ["bonds", "local_damping"], "beam")
    sc["tube"] = [_tube("beam", length_A, bonds_span=True)]
    sc["group"] = [{"name": "clamp", "tube": "beam", "elements": [0, 0]},
                   {"name": "tip", "tube": "beam", "elements": [-1, -1]}]
    sc["damping"] = {"local_alpha": 0.7}
    sc["stage"] = [{"name": "load", "_role": "relax", "steps": 2000000, "min_steps": 2000, "until_max_force": tol,
                    "action": [{"type": "fix", "group": "clamp"},
                               {"type": "force", "group": "tip", "value": ["0 eV/A", force, "0 eV/A"]}]}]
    return sc


def vibration(length_A, swing_ps, sample_ps, force="0.05 eV/A"):
    """Preloaded cantilever released without damping; tip sampled every sample_ps."""
    sc = _base("vibration", ["bonds", "local_damping"], "vibration")
    sc["tube"] = [_tube("beam", length_A, bonds_span=True)]
    sc["group"] = [{"name": "clamp", "tube": "beam", "elements": [0, 0]},
                   {"name": "tip", "tube": "beam", "elements": [-1, -1]}]
    sc["damping"] = {"local_alpha": 0.7}
    sc["stage"] = [
        {"name": "preload", "_role": "relax", "steps": 1000000, "min_steps": 1000, "until_max_force": "1e-5 eV/A",
         "action": [{"type": "fix", "group": "clamp"},
                    {"type": "force", "group": "tip", "value": ["0 eV/A", force, "0 eV/A"]}]},
        {"name": "swing", "_time_ps": swing_ps, "_sample_ps": sample_ps, "damping": {"local_alpha": 0.0},
         "action": [{"type": "fix", "group": "clamp"}]},
    ]
    return sc


def ring(length_A, bend_ps, slide_ps, settle_ps, overlap="30 nm", layer_gap="2.4 nm", cells=None):
    """configs/ring.toml with stage lengths in simulated time (same protocol at any dt).
    `cells`: a coarser default tube (quick mode: a ring must be ~400 nm long to hold)."""
    sc = _base("ring", ["bonds", "vdw", "viscous_damping", "local_damping"], "ring")
    sc["tube"] = [_tube("mwcnt", length_A)]
    if cells:
        sc["tube"][0]["cells_per_element"] = cells
    sc["vdw"] = {"skin": "10 A", "exclusion": "101.6 A", "core_switch_D": 0.25}
    sc["damping"] = {"viscous_rate": "5e-3 1/ps", "local_alpha": 0.7}
    sc["stage"] = [
        {"name": "bend", "_time_ps": bend_ps,
         "action": [{"type": "bend_loop", "tube": "mwcnt", "overlap": overlap, "layer_gap": layer_gap}]},
        {"name": "slide", "_time_ps": slide_ps, "damping": {"local_alpha": 0.0, "viscous_rate": "5e-3 1/ps"}},
        {"name": "settle", "_role": "relax", "_time_ps": settle_ps, "_min_time_ps": settle_ps / 15,
         "until_max_force": "1e-3 eV/A", "damping": {"local_alpha": 0.7, "viscous_rate": "0 1/ps"}},
    ]
    sc["output"]["_thermo_lines"] = 100
    return sc
