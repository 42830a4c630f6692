#pragma once
// The bonds' bending law a scene asks for: rippling past a critical curvature
// when it lists that effect (src/effects/rippling_effect.cpp), else linear.
// (Here, not in that file: the scene library is built without Kokkos.)
#include "bending_law.hpp"
#include "scene/scene.hpp"

namespace cntdem {

inline BendingLaw bending_law(const Scene& scene) {
  BendingLaw law;
  if (!scene.has("rippling")) return law;
  const EffectParams& p = scene.effect_params.at("rippling");
  law.critical_curvature = p.number("critical_curvature");
  law.ratio = p.number("stiffness_ratio");
  return law;
}

}  // namespace cntdem
