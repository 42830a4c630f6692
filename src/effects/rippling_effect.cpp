// Rippling: past a critical curvature the bonds' bending stiffness drops to a
// fraction of kn Ib (law: kernels/bending_law.hpp; applied inside the bond
// kernels of either formulation).
#include "effects/effect_catalog.hpp"

namespace cntdem {

EffectSchema rippling_effect_schema() {
  constexpr double per_nm = 0.1;  // the internal curvature unit is 1/A
  EffectSchema e;
  e.name = "rippling";
  e.description =
      "bending past a critical curvature with a reduced stiffness (the rippled walls of a bent MWCNT), elastic";
  e.section = "rippling";
  e.keys = {
      KeySchema::quantity("critical_curvature", Dimension::Curvature, "1/nm", 1e-4, 10, "0.3 1/nm",
                          "kappa_c: a bond whose bending angle exceeds kappa_c L0 bends with the reduced stiffness; "
                          "0.3 1/nm for the paper's tube (docs/model.md, Rippling)",
                          0.3 * per_nm),
      KeySchema::number("stiffness_ratio", 0.01, 1, "0.65",
                        "bending stiffness past kappa_c as a fraction of kn Ib (E I): 0.65, the ~35% drop measured "
                        "in atomistic bending of MWCNTs (docs/model.md, Rippling)",
                        0.65)};
  e.point = EffectSchema::Point::BondLaw;
  e.required_effects = {"bonds"};
  e.needs = "the bonds effect (it changes their bending law; E_bond includes it)";
  return e;
}

}  // namespace cntdem
