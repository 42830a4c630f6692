#pragma once
// The "vibration" analysis of a run: which tip to sample and the run.json
// record (fitted first bending frequency against Euler-Bernoulli theory).
// Tube 0 is the beam; it is a cantilever when the last stage fixes its first
// element, else free-free.
#include <nlohmann/json.hpp>
#include <optional>

#include "analysis/vibration_analysis.hpp"
#include "system/host_system.hpp"

namespace cntdem {

// The sampler for scenes with analysis = "vibration", else none.
inline std::optional<TipSeries> vibration_series_for(const Scene& scene, const HostSystem& host) {
  if (scene.analysis != Analysis::Vibration || host.tubes.empty()) return std::nullopt;
  const TubeLayout& t = host.tubes[0];
  const int tip = t.first + t.count - 1;
  return TipSeries(tip, {host.x[3 * tip], host.x[3 * tip + 1], host.x[3 * tip + 2]},
                   {t.direction[0], t.direction[1], t.direction[2]});
}

inline bool beam_is_clamped(const Scene& scene) {
  for (const auto& a : scene.stages.back().actions) {
    const GroupSpec* g = a.type == ActionType::Fix ? scene.group(a.group) : nullptr;
    if (g && g->tube == 0 && g->first == 0 && a.dofs == DofSet::All) return true;
  }
  return false;
}

inline nlohmann::json vibration_record(const Scene& scene, const HostSystem& host, const TipSeries& s) {
  const TubeLayout& t = host.tubes.at(0);
  const TubeParams& p = host.types.at(t.type);
  const bool clamped = beam_is_clamped(scene);
  // cantilever: clamped element centre to tip centre; free-free: N cells of length T
  const double L = (clamped ? t.count - 1 : t.count) * p.spacing;
  const double EI = p.youngs * p.bend_inertia, mu = p.mass / p.spacing;
  const double f_eb = euler_bernoulli_frequency(EI, mu, L, clamped);
  const VibrationFit fit = fit_vibration(s.times(), s.displacements());
  nlohmann::json j = {{"type", "vibration"},
                      {"boundary", clamped ? "clamped-free" : "free-free"},
                      {"length_A", L},
                      {"samples", fit.samples},
                      {"release_deflection_A", s.release_deflection()},
                      {"euler_bernoulli_frequency_per_ps", f_eb},
                      {"bending_stiffness_eV_A", EI},
                      {"shear_stiffness_eV_per_A", p.shear * p.area},
                      {"mass_per_length_amu_per_A", mu},
                      {"rotary_inertia_per_length_amu_A", p.inertia / p.spacing},
                      {"ok", fit.ok}};
  if (!fit.ok) {
    j["why"] = fit.why;
    return j;
  }
  j["frequency_per_ps"] = fit.frequency;
  j["zero_crossing_frequency_per_ps"] = fit.zero_crossing_frequency;
  j["periods_recorded"] = fit.periods;
  j["amplitude_A"] = fit.amplitude;
  j["fit_rms_relative"] = fit.fit_rms_relative;
  j["relative_difference"] = fit.frequency / f_eb - 1.0;
  return j;
}

}  // namespace cntdem
