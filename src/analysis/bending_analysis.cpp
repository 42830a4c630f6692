#include "analysis/bending_analysis.hpp"

#include <cmath>

#include "effects/rippling.hpp"
#include "scene/scene_types.hpp"

namespace cntdem {
namespace {

double chord(const std::vector<double>& x, int a, int b, double* out) {
  double l2 = 0;
  for (int c = 0; c < 3; ++c) out[c] = x[3 * b + c] - x[3 * a + c], l2 += out[c] * out[c];
  return std::sqrt(l2);
}

}  // namespace

double chain_curvature(const std::vector<double>& x, int first, int count) {
  if (count < 3) return 0;
  double sum = 0;
  for (int i = first + 1; i < first + count - 1; ++i) {
    double a[3], b[3];
    const double la = chord(x, i - 1, i, a), lb = chord(x, i, i + 1, b);
    const double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2], cz = a[0] * b[1] - a[1] * b[0];
    const double turn = std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
    sum += turn / (0.5 * (la + lb));
  }
  return sum / (count - 2);
}

double end_moment(const Scene& scene, const HostSystem& host, const StageSpec& stage, long k) {
  const TubeLayout& t = host.tubes.at(0);
  const double f = stage.steps > 0 ? std::min(1.0, std::max(0.0, static_cast<double>(k) / stage.steps)) : 1.0;
  double m[3] = {0, 0, 0};
  for (const auto& a : stage.actions) {
    if (a.type != ActionType::Moment) continue;
    const GroupSpec* g = scene.group(a.group);
    if (!g || g->tube != 0 || g->first > t.count - 1 || g->last < t.count - 1) continue;
    for (int c = 0; c < 3; ++c) m[c] += a.value[c] * ramp_factor(a.ramp, f);
  }
  return std::sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
}

double law_energy(double EI, double kappa, double critical_curvature, double ratio) {
  // the bond law's E / k in the bending angle, here in the curvature (the same function)
  if (!(critical_curvature > 0) || kappa <= critical_curvature) return 0.5 * EI * kappa * kappa;
  return EI * BendingLaw::rippled_energy_per_stiffness(kappa, critical_curvature, ratio);
}

std::optional<BendingSeries> bending_series_for(const Scene& scene, const HostSystem& host) {
  if (scene.analysis != Analysis::Bending || host.tubes.empty()) return std::nullopt;
  return BendingSeries{};
}

nlohmann::json bending_record(const Scene& scene, const HostSystem& host, const BendingSeries& s,
                              const std::vector<double>& final_x, double final_moment) {
  const TubeLayout& t = host.tubes.at(0);
  const TubeParams& p = host.types.at(t.type);
  const double EI = p.youngs * p.bend_inertia;
  const BendingLaw law = bending_law(scene);
  const double kc = law.critical_curvature, r = law.ratio;
  std::vector<double> kappa_per_nm, moment;
  for (std::size_t i = 0; i < s.moments().size(); ++i)
    kappa_per_nm.push_back(s.curvatures()[i] * 10), moment.push_back(s.moments()[i]);
  const double m_end = final_moment;
  const double kappa = chain_curvature(final_x, t.first, t.count);
  // the curvature the law predicts for the final moment (M = EI kappa, beyond kappa_c EI (kappa_c + r (kappa -
  // kappa_c)))
  const double m_c = EI * kc;
  const double predicted = (kc > 0 && m_end > m_c) ? kc + (m_end - m_c) / (r * EI) : m_end / EI;
  nlohmann::json j = {{"type", "bending"},
                      {"bending_stiffness_eV_A", EI},
                      {"rippling", kc > 0},
                      {"critical_curvature_per_nm", kc * 10},
                      {"stiffness_ratio", r},
                      {"critical_moment_eV", m_c},
                      {"steps", s.steps()},
                      {"moment_eV", moment},
                      {"curvature_per_nm", kappa_per_nm},
                      {"final_moment_eV", m_end},
                      {"final_curvature_per_nm", kappa * 10},
                      {"predicted_curvature_per_nm", predicted * 10},
                      {"predicted_bond_energy_eV", law_energy(EI, predicted, kc, r) * (t.count - 1) * p.spacing},
                      {"relative_difference", predicted > 0 ? kappa / predicted - 1 : 0.0}};
  return j;
}

}  // namespace cntdem
