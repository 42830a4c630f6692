// The coarse-grained van der Waals attraction between tubes (kernels:
// vdw_law.hpp, vdw_nearest.hpp, vdw_multi.hpp, neighbor_list.hpp).
#include "effects/effect_catalog.hpp"

namespace cntdem {

EffectSchema vdw_effect_schema() {
  EffectSchema e;
  e.name = "vdw";
  e.description =
      "coarse-grained van der Waals contact between tube segments (Eq. (1) or Eq. (2)), cell-list neighbours";
  e.section = "vdw";
  e.keys = {
      KeySchema::choice("rule", names_of<VdwRule>(), "from [model] preset (recommended: multi, paper: nearest)",
                        "nearest: the nearest element per adjacent tube segment (the paper); multi: the neighbour "
                        "tube as a continuous line (no sliding corrugation)"),
      KeySchema::choice("energy", names_of<VdwEnergy>(), "from [model] preset (recommended: eq2, paper: eq1)",
                        "eq1: the paper's closed form; eq2: the exact surface integral, tabulated once"),
      KeySchema::choice("cutoff", names_of<VdwCutoff>(), "from [model] preset (recommended: tapered, paper: hard)",
                        "hard: V jumps to 0 at 2R; tapered: a C2 switch to zero over taper_width"),
      KeySchema::quantity("taper_width", Dimension::Length, "A", 0.1, 1000, "20% of the cutoff",
                          "with cutoff = \"tapered\" only; must stay outside the potential well"),
      KeySchema::quantity("skin", Dimension::Length, "A", 0.1, 1000, "10 A",
                          "Verlet skin; the list is rebuilt when an element has moved half of it"),
      KeySchema::quantity("exclusion", Dimension::Length, "A", 0, 1e6, "2 cutoffs",
                          "same-tube pairs closer than this along the chain do not interact"),
      KeySchema::number("core_switch_D", 0.05, 0.34, "0.25",
                        "below this normalised distance D the law continues as its tangent (a constant repulsion)")};
  e.point = EffectSchema::Point::Forces;
  e.order = 20;
  e.energies = {"vdw"};
  e.state =
      "the neighbour list's build positions, build count and stale flag (the list is rebuilt from them on restart)";
  e.needs = "a neighbour list (counting-sort cell list, full list within cutoff + skin)";
  e.read_by_schema = false;  // Scene::vdw, read in scene_parser.cpp
  return e;
}

}  // namespace cntdem
