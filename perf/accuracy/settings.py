"""The knob settings of the accuracy study: one line per knob value.

Each setting is a dict of scene overrides, keyed like the scene file
("section.key"), with these extras:
  "tube.K"    applies to every [[tube]]            (e.g. tube.cells_per_element)
  "stage.K"   applies to every [[stage]]
  "relax.K"   applies to the relaxation stages only (damped stages that stop on
              a residual force: the candidates for an energy minimiser)
  "cli"       extra command-line arguments for `cntdem run` (a list)
A section whose effect a scene does not use ([vdw] without "vdw", [bonds]
without "bonds") is not written: the knob does not apply to that scene and its
result is the baseline's.

A value the program does not know yet (the scene parser refuses the key or the
value) makes the setting "not available" instead of failing the study; as the
knobs land in the program they simply start to run. The key names follow the
scene options documented in docs/scene_reference.md.
"""

# Setting: (id, knob, value label, overrides, in_quick, in_ring)
#   in_ring: run the ring observable for it in full mode (the ring costs ~1-2 min a run)
SETTINGS = [
    # id                  knob                  value              overrides
    ("baseline",          "baseline",           "paper",           {},                                          True,  True),
    ("vdw-eq2",           "vdW energy",         "Eq. (2) table",   {"vdw.energy": "eq2"},                       True,  True),
    ("vdw-multi",         "vdW pair rule",      "multi-neighbour", {"vdw.rule": "multi"},                       False, True),
    ("vdw-tapered",       "vdW cutoff",         "tapered",         {"vdw.cutoff": "tapered"},                   False, True),
    ("skin-2",            "vdW skin",           "2 A",             {"vdw.skin": "2 A"},                         False, False),
    ("skin-20",           "vdW skin",           "20 A",            {"vdw.skin": "20 A"},                        False, False),
    ("bonds-total",       "bond formulation",   "total",           {"bonds.formulation": "total"},              False, True),
    ("verlet",            "integrator",         "velocity Verlet", {"time.integrator": "velocity_verlet"},      False, True),
    ("dt-0.25",           "time step",          "0.25 dt_c",       {"time.safety": 0.25},                       True,  False),
    ("dt-0.8",            "time step",          "0.8 dt_c",        {"time.safety": 0.8},                        False, True),
    ("cells-1",           "coarse-graining",    "1 cell/element",  {"tube.cells_per_element": 1},               False, False),
    ("cells-4",           "coarse-graining",    "4 cells/element", {"tube.cells_per_element": 4},               True,  True),
    ("cells-8",           "coarse-graining",    "8 cells/element", {"tube.cells_per_element": 8},               False, False),
    ("fire",              "relaxation",         "FIRE",            {"relax.method": "fire"},                    False, True),
    ("precision-mixed",   "precision",          "mixed",           {"precision.forces": "mixed"},               True,  True),
]

# The most accurate value of each knob, combined: the reference every error
# is measured against (settings that are not available are left out of it).
REFERENCE_FROM = ["vdw-eq2", "vdw-multi", "vdw-tapered", "bonds-total", "verlet", "dt-0.25", "cells-1", "fire"]
# The ring reference leaves out the two knobs that multiply its cost (1 cell
# per element doubles the elements, 0.25 dt_c doubles the steps: ~6x, ~10 min).
RING_REFERENCE_SKIP = ["dt-0.25", "cells-1"]

# A candidate default: chosen from the front of a full run (see docs/validation.md,
# "Accuracy and cost"). Settings not available are left out of it.
RECOMMENDED_FROM = ["vdw-eq2", "vdw-multi", "vdw-tapered", "dt-0.8"]
# The same without the multi rule: the candidate if the multi rule's cost at scale (the film
# observable) is more than the accuracy it buys is worth (docs/validation.md says which won).
CANDIDATE_NEAREST_FROM = ["vdw-eq2", "vdw-tapered", "dt-0.8"]
CANDIDATES = ("reference", "recommended", "candidate-nearest")


def by_id():
    return {s[0]: s for s in SETTINGS}


def combine(ids, available):
    """Union of the overrides of the available settings in `ids` (later wins)."""
    table = by_id()
    out, used = {}, []
    for i in ids:
        if i in available:
            for k, v in table[i][3].items():
                if k == "cli":
                    out["cli"] = out.get("cli", []) + list(v)
                else:
                    out[k] = v
            used.append(i)
    return out, used
