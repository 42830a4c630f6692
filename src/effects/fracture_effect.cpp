// Bond fracture: parallel bonds that break for good above a tensile or shear
// strength (kernels: bond_strength.hpp; stage: src/run/fracture_stage.hpp).
#include "effects/effect_catalog.hpp"
#include "params/constants.hpp"

namespace cntdem {

EffectSchema fracture_effect_schema() {
  constexpr double GPa = constants::eV_A3_per_GPa;  // the internal stress unit is eV/A^3
  EffectSchema e;
  e.name = "fracture";
  e.description = "parallel bonds break for good when their largest tensile or shear stress exceeds a strength";
  e.section = "fracture";
  e.keys = {
      KeySchema::quantity("tensile_strength", Dimension::Pressure, "GPa", 0.01, 1000, "40 GPa",
                          "sigma_c of sigma = -F_n/A + |M_b| rb/I on the bond's disk of radius rb (PFC3D); 40 GPa: "
                          "a measured wall strength of 30 GPa over the three walls' area (docs/model.md, Fracture)",
                          40 * GPa),
      KeySchema::quantity("shear_strength", Dimension::Pressure, "GPa", 0.01, 1000, "40 GPa",
                          "tau_c of tau = |F_s|/A + |M_t| rb/J; equal to the tensile strength unless known otherwise",
                          40 * GPa),
      KeySchema::number("weibull_modulus", 0, 100, "0 (every bond the same)",
                        "m > 0: each bond's strengths are the values above times (-ln(1-u))^(1/m), u uniform from "
                        "a hash of (seed, bond): the same on every backend and thread count"),
      KeySchema::number("seed", 0, 1e15, "1", "seed of the strength scatter (a whole number)", 1)};
  e.point = EffectSchema::Point::AfterForces;
  e.order = 15;  // after the bonds' forces
  e.required_effects = {"bonds"};
  e.energies = {"released"};  // the elastic energy the broken bonds held when they broke
  e.state = "each bond's intact flag, break step and mode, stresses and energy at the break; the strengths";
  e.needs = "the bond loads of the step (bonds)";
  return e;
}

}  // namespace cntdem
