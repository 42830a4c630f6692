// A flat graphite substrate: a wall attracting every element with the vdW of
// a carbon half-space (law: src/params/substrate_law.hpp, kernels/substrate*.hpp;
// stage: src/run/substrate_stage.hpp).
#include <cmath>
#include <cstdio>

#include "effects/effect_catalog.hpp"
#include "params/constants.hpp"

namespace cntdem {

EffectSchema substrate_effect_schema() {
  // graphite: layers of graphene (a_cc = 1.42 A) 3.35 A apart
  const double graphene = 4.0 / (3.0 * std::sqrt(3.0) * constants::a_cc * constants::a_cc);
  const double graphite = graphene / 3.35;
  char density_text[64];
  std::snprintf(density_text, sizeof density_text, "%.5g (graphite)", graphite);
  EffectSchema e;
  e.name = "substrate";
  e.description = "a flat graphite substrate: a wall attracting the tubes with the vdW of a carbon half-space";
  e.section = "substrate";
  e.keys = {
      KeySchema::choice("normal", {"+z", "-z", "+x", "-x", "+y", "-y"}, "+z",
                        "the surface is the plane <axis> = height, the tubes on the side the sign says "
                        "(+z: above it); the axis must not be periodic"),
      KeySchema::quantity("height", Dimension::Length, "A", -1e7, 1e7, "0 A",
                          "where the surface is along the normal's axis at t = 0"),
      KeySchema::quantity("velocity", Dimension::Velocity, "A/ps", -1e3, 1e3, "0 A/ps",
                          "the wall moves along its normal at this speed (positive: towards the tubes)"),
      KeySchema::number("atom_density", 1e-3, 1, density_text,
                        "carbon atoms per A^3 of the half-space; the default is graphite, the model's graphene "
                        "layers 3.35 A apart",
                        graphite),
      KeySchema::quantity("cutoff", Dimension::Length, "A", 1, 1000, "40 A",
                          "no interaction beyond this gap between an element's outer wall and the surface; the "
                          "energy is shifted to zero there",
                          40.0),
      KeySchema::number("core_switch_D", 0.05, 1, "0.25",
                        "below a gap of core_switch_D r the law continues linearly (a constant repulsion), as the "
                        "tube-tube law does",
                        0.25)};
  e.point = EffectSchema::Point::Forces;
  e.order = 25;  // after the bonds, fracture and vdW (independent of them)
  e.energies = {"substrate"};
  e.needs = "nothing: one pass over the elements";
  return e;
}

}  // namespace cntdem
