#pragma once
// The "bending" analysis: a tube (tube 0) bent by moments on its end elements.
// At every check the run samples the moment on the last element (the stage's
// moment actions there, ramped as they are applied) and the tube's curvature
// from its positions; run.json gets the moment-curvature series and the
// curve the bending law predicts (linear EI, or rippling past kappa_c).
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "system/host_system.hpp"
#include "scene/scene.hpp"

namespace cntdem {

// Mean curvature (1/A) of the chain of elements first..first+count-1: the
// turning angle between consecutive chords over their mean length, averaged
// over the interior elements (a uniformly bent chain gives kappa exactly).
double chain_curvature(const std::vector<double>& x, int first, int count);

// The moment (eV, magnitude) the current stage applies to the last element of
// tube 0 after k of its steps, with the action's ramp.
double end_moment(const Scene& scene, const HostSystem& host, const StageSpec& stage, long k);

// The bending energy per length (eV/A) the bond law stores at curvature kappa:
// 1/2 EI kappa^2, or with rippling past kappa_c the law of kernels/bending_law.hpp.
double law_energy(double EI, double kappa, double critical_curvature, double ratio);

class BendingSeries {
 public:
  void add(long step, double moment, double curvature) {
    steps_.push_back(step), moments_.push_back(moment), curvatures_.push_back(curvature);
  }
  const std::vector<double>& moments() const { return moments_; }
  const std::vector<double>& curvatures() const { return curvatures_; }
  const std::vector<long>& steps() const { return steps_; }

 private:
  std::vector<long> steps_;
  std::vector<double> moments_, curvatures_;
};

// The sampler for scenes with analysis = "bending", else none.
std::optional<BendingSeries> bending_series_for(const Scene& scene, const HostSystem& host);

// run.json's record: the series (moment in eV = eV, curvature in 1/nm), the
// law's parameters and, at the final moment (after the last step), measured
// against predicted curvature.
nlohmann::json bending_record(const Scene& scene, const HostSystem& host, const BendingSeries& s,
                              const std::vector<double>& final_x, double final_moment);

}  // namespace cntdem
