// PFC local damping, fused into the integration kernels (kernels/damping.hpp).
#include "effects/effect_catalog.hpp"

namespace cntdem {

EffectSchema local_damping_effect_schema() {
  EffectSchema e;
  e.name = "local_damping";
  e.description = "PFC local damping: each force and torque component is reduced by alpha |F| against the motion";
  e.section = "damping";
  e.keys = {KeySchema::number("local_alpha", 0.0, 0.99, "0.7",
                              "damping coefficient; also in [stage.damping] (0 switches it off for the stage); "
                              "lowers the critical time step by sqrt(1 + alpha)")};
  e.point = EffectSchema::Point::Integration;
  e.read_by_schema = false;  // Scene::damping, read in scene_parser.cpp
  return e;
}

}  // namespace cntdem
