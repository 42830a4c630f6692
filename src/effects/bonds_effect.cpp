// The parallel bonds between consecutive elements of a tube (kernels:
// parallel_bond.hpp / parallel_bond_total.hpp; stages in src/run/).
#include "effects/effect_catalog.hpp"

namespace cntdem {

EffectSchema bonds_effect_schema() {
  EffectSchema e;
  e.name = "bonds";
  e.description = "PFC parallel bonds between consecutive elements: stretch, shear, twist, bending";
  e.section = "bonds";
  e.keys = {KeySchema::choice("formulation", names_of<BondFormulation>(), "incremental",
                              "incremental: the PFC3D bond of the paper (loads updated from relative velocities); "
                              "total: strains of the current state against the reference, energy conserving "
                              "(docs/bond_formulations.md)")};
  e.point = EffectSchema::Point::Forces;
  e.order = 10;
  e.energies = {"bond"};
  e.state = "incremental: each bond's stored shear force, moments and normal; total: each bond's reference frames";
  e.read_by_schema = false;  // Scene::bonds, read in scene_parser.cpp
  return e;
}

}  // namespace cntdem
