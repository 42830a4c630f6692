#include "analysis/tension_analysis.hpp"

#include <algorithm>
#include <cmath>

namespace cntdem {

void TensionSeries::add(long step, double box_length, double stress_GPa) {
  if (steps_.empty()) length0_ = box_length;
  steps_.push_back(step);
  strain_.push_back(box_length / length0_ - 1.0);
  stress_.push_back(stress_GPa);
}

nlohmann::json TensionSeries::record() const {
  const char* axis = axis_ == 0 ? "x" : axis_ == 1 ? "y" : "z";
  nlohmann::json j = {{"axis", axis},
                      {"box_length_start_A", length0_},
                      {"steps", steps_},
                      {"strain", strain_},
                      {"stress_GPa", stress_}};
  if (stress_.size() < 3) {
    j["why"] = "fewer than 3 samples: no modulus or strength";
    return j;
  }
  const std::size_t peak = static_cast<std::size_t>(std::max_element(stress_.begin(), stress_.end()) - stress_.begin());
  // the initial, elastic part: strains up to a fifth of the strain at the peak
  const double upto = 0.2 * strain_[peak];
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int m = 0;
  for (std::size_t k = 0; k <= peak; ++k)
    if (strain_[k] <= upto)
      sx += strain_[k], sy += stress_[k], sxx += strain_[k] * strain_[k], sxy += strain_[k] * stress_[k], ++m;
  if (!(stress_[peak] > 0)) {  // nothing to call a strength or a tensile modulus
    j["why"] = "the stress stayed compressive (largest " + std::to_string(stress_[peak]) +
               " GPa): no tensile peak, no modulus";
    j["largest_stress_GPa"] = stress_[peak];
    return j;
  }
  j["strength_GPa"] = stress_[peak];
  j["strain_at_strength"] = strain_[peak];
  j["modulus_fit_samples"] = m;
  j["modulus_fit_max_strain"] = upto;
  const double den = m * sxx - sx * sx;
  if (m >= 3 && den > 0)
    j["modulus_GPa"] = (m * sxy - sx * sy) / den;
  else
    j["why"] = "fewer than 3 samples before a fifth of the peak's strain: no modulus (check more often)";
  return j;
}

std::optional<TensionSeries> tension_series_for(const Scene& scene) {
  for (const auto& st : scene.stages)
    for (const auto& a : st.actions)
      if (a.type == ActionType::DeformBox) return TensionSeries(static_cast<int>(a.axis));
  return std::nullopt;
}

}  // namespace cntdem
