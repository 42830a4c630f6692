// Global viscous damping, fused into the integration kernels (kernels/damping.hpp).
#include "effects/effect_catalog.hpp"

namespace cntdem {

EffectSchema viscous_damping_effect_schema() {
  EffectSchema e;
  e.name = "viscous_damping";
  e.description = "global viscous damping: a force -rate m v and torque -rate I omega on every element";
  e.section = "damping";
  e.keys = {KeySchema::quantity("viscous_rate", Dimension::Rate, "1/ps", 0, 1e3, "0 1/ps",
                                "damping rate; also in [stage.damping] (0 switches it off for the stage)")};
  e.point = EffectSchema::Point::Integration;
  e.read_by_schema = false;  // Scene::damping, read in scene_parser.cpp
  return e;
}

}  // namespace cntdem
