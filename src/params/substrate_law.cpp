#include "params/substrate_law.hpp"

#include <cmath>
#include <stdexcept>

#include "params/tube_params.hpp"

namespace cntdem {

double graphite_atom_density(const TubeParams& p) { return p.rho_c / 3.35; }

void wall_atom_energy(const TubeParams& p, double rho_v, double h, double& rep, double& att) {
  const double s3 = std::pow(p.sigma / h, 3), pre = 2.0 * M_PI * rho_v * p.epsilon * std::pow(p.sigma, 3);
  rep = pre * (2.0 / 45.0) * s3 * s3 * s3;
  att = pre * (1.0 / 3.0) * s3;
}

void substrate_element_parts(const TubeParams& p, double rho_v, double gap, double& rep, double& att, int points) {
  const double r = p.tube_radius;
  double sr = 0, sa = 0;
  for (int k = 0; k < points; ++k) {
    const double phi = 2.0 * M_PI * k / points;
    double ur, ua;
    wall_atom_energy(p, rho_v, gap + r * (1.0 - std::cos(phi)), ur, ua);
    sr += ur, sa += ua;
  }
  const double w = p.rho_c * r * p.spacing * 2.0 * M_PI / points;
  rep = w * sr;
  att = w * sa;
}

SubstrateAsymptote substrate_asymptote(const TubeParams& p, double rho_v) {
  const double r = p.tube_radius, s = p.sigma;
  const double I9 = std::sqrt(M_PI) * std::tgamma(8.5) / std::tgamma(9.0);
  const double I3 = std::sqrt(M_PI) * std::tgamma(2.5) / std::tgamma(3.0);
  const double C = 2.0 * M_PI * p.rho_c * rho_v * p.epsilon * std::pow(s, 3) * p.spacing * std::sqrt(2.0) * r;
  SubstrateAsymptote a;
  a.rep = C * (2.0 / 45.0) * std::pow(s / r, 9) * I9;
  a.att = C * (1.0 / 3.0) * std::pow(s / r, 3) * I3;
  return a;
}

SubstrateTable tabulate_substrate(const TubeParams& p, double rho_v, double D_lo, double D_hi, int intervals) {
  if (!(D_lo > 0) || !(D_hi > D_lo) || intervals < 4)
    throw std::invalid_argument("tabulate_substrate: needs 0 < D_lo < D_hi and >= 4 intervals");
  SubstrateTable t;
  t.D_lo = D_lo;
  t.D_hi = D_hi;
  t.power = substrate_asymptote(p, rho_v);
  const double h = (D_hi - D_lo) / intervals;
  std::vector<double> rep(intervals + 1), att(intervals + 1);
  for (int k = 0; k <= intervals; ++k) {
    const double D = D_lo + k * h;
    double vr, va;
    substrate_element_parts(p, rho_v, D * p.tube_radius, vr, va);
    rep[k] = vr / (t.power.rep * std::pow(D, -8.5));
    att[k] = va / (t.power.att * std::pow(D, -2.5));
  }
  t.rep = fit_uniform_spline(D_lo, h, rep);
  t.att = fit_uniform_spline(D_lo, h, att);
  return t;
}

void substrate_table_energy(const SubstrateTable& t, double D, double& V, double& dV) {
  double r, dr, d2r, a, da, d2a;
  t.rep.eval(D, r, dr, d2r);
  t.att.eval(D, a, da, d2a);
  const double p25 = std::pow(D, -2.5), p85 = std::pow(D, -8.5);
  V = t.power.rep * p85 * r - t.power.att * p25 * a;
  dV = t.power.rep * p85 * (dr - 8.5 * r / D) - t.power.att * p25 * (da - 2.5 * a / D);
}

}  // namespace cntdem
