#pragma once
// [model] preset: the defaults of the accuracy knobs, each still overridable
// by its own key. "recommended" is what a scene file gets without a [model]
// table: the point of the accuracy study's Pareto fronts (docs/validation.md "Accuracy and
// cost", perf/results/accuracy/) that is never worse than the paper's model, is cheaper per
// ring (0.79x) and costs 1.7x per simulated ps on a film, where it alone gets the cohesion of
// crossing tubes right (0.08% against 7-13%). "paper" is the paper's model, the documented
// baseline that configs/ring.toml and the reproduction tests state.
#include <string>
#include <vector>

#include "scene/scene_types.hpp"

namespace cntdem {

struct ModelPreset {
  const char* name;
  VdwRule vdw_rule;      // [vdw] rule
  VdwEnergy vdw_energy;  // [vdw] energy
  VdwCutoff vdw_cutoff;  // [vdw] cutoff
  double time_safety;    // [time] safety: dt as a fraction of the critical step
};

inline const std::vector<ModelPreset>& model_presets() {
  static const std::vector<ModelPreset> presets = {
      // the paper: Eq. (1), nearest element per adjacent segment, hard cutoff, dt = 0.5 dt_c
      {"paper", VdwRule::Nearest, VdwEnergy::Eq1, VdwCutoff::Hard, 0.5},
      // the study's front: the exact Eq. (2) table (no 3.4% overbinding, same cost), the
      // multiple-neighbour rule (no artificial sliding barrier), a tapered cutoff (no
      // energy jump at 2R), dt = 0.8 dt_c (on every front it enters, < 1% on the ring)
      {"recommended", VdwRule::Multi, VdwEnergy::Eq2, VdwCutoff::Tapered, 0.8},
  };
  return presets;
}

inline const ModelPreset* find_model_preset(const std::string& name) {
  for (const auto& p : model_presets())
    if (name == p.name) return &p;
  return nullptr;
}

}  // namespace cntdem
