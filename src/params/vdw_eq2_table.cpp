#include "params/vdw_eq2_table.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "params/tube_params.hpp"
#include "params/vdw_integrals.hpp"

namespace cntdem {

void UniformSpline::eval(double x, double& f, double& df, double& d2f) const {
  const int n = intervals();
  const double u = (x - x0) / h;
  int k = static_cast<int>(std::floor(u));
  k = k < 0 ? 0 : (k >= n ? n - 1 : k);
  const double s = u - k;
  f = a[k] + s * (b[k] + s * (c[k] + s * d[k]));
  df = (b[k] + s * (2.0 * c[k] + 3.0 * s * d[k])) / h;
  d2f = (2.0 * c[k] + 6.0 * s * d[k]) / (h * h);
}

UniformSpline fit_uniform_spline(double x0, double h, const std::vector<double>& f) {
  const int n = static_cast<int>(f.size()) - 1;  // intervals
  if (n < 4 || !(h > 0)) throw std::invalid_argument("fit_uniform_spline: needs >= 5 nodes and h > 0");
  // Node slopes m_k of the C2 cubic: m_{k-1} + 4 m_k + m_{k+1} = 3 (f_{k+1} - f_{k-1}) / h, with the
  // end slopes clamped to fourth-order one-sided differences. Thomas algorithm (diagonally dominant).
  std::vector<double> m(n + 1);
  m[0] = (-25 * f[0] + 48 * f[1] - 36 * f[2] + 16 * f[3] - 3 * f[4]) / (12 * h);
  m[n] = (25 * f[n] - 48 * f[n - 1] + 36 * f[n - 2] - 16 * f[n - 3] + 3 * f[n - 4]) / (12 * h);
  std::vector<double> cp(n + 1, 0.0), dp(n + 1, 0.0);
  for (int k = 1; k < n; ++k) {
    double rhs = 3.0 * (f[k + 1] - f[k - 1]) / h;
    if (k == 1) rhs -= m[0];
    if (k == n - 1) rhs -= m[n];
    const double sub = k == 1 ? 0.0 : 1.0;
    const double denom = 4.0 - sub * cp[k - 1];
    cp[k] = 1.0 / denom;
    dp[k] = (rhs - sub * dp[k - 1]) / denom;
  }
  for (int k = n - 1; k >= 1; --k) m[k] = dp[k] - (k + 1 < n ? cp[k] * m[k + 1] : 0.0);
  UniformSpline s;
  s.x0 = x0;
  s.h = h;
  for (int k = 0; k < n; ++k) {  // Hermite form on [0, 1]
    const double df = f[k + 1] - f[k], m0 = h * m[k], m1 = h * m[k + 1];
    s.a.push_back(f[k]);
    s.b.push_back(m0);
    s.c.push_back(3.0 * df - 2.0 * m0 - m1);
    s.d.push_back(-2.0 * df + m0 + m1);
  }
  return s;
}

VdwEq2Table tabulate_vdw_eq2(const TubeParams& p, double D_lo, double D_hi, int intervals) {
  if (!(D_lo > 0) || !(D_hi > D_lo) || intervals < 4)
    throw std::invalid_argument("tabulate_vdw_eq2: needs 0 < D_lo < D_hi and >= 4 intervals");
  VdwEq2Table t;
  t.D_lo = D_lo;
  t.D_hi = D_hi;
  const double h = (D_hi - D_lo) / intervals;
  std::vector<double> rep(intervals + 1), att(intervals + 1);
  Eq2Options opt;
  opt.rel_tol = 1e-11;
  for (int k = 0; k <= intervals; ++k) {
    const double D = D_lo + k * h;
    const Eq2Result e = vdw_eq2(p, p.tube_radius * (D + 2.0), opt);
    if (!e.converged)
      throw std::runtime_error("tabulate_vdw_eq2: Eq. (2) quadrature did not converge at D = " + std::to_string(D));
    rep[k] = e.repulsion / (4.0 * p.eps_prime * p.A * std::pow(D, -9.5));
    att[k] = e.attraction / (4.0 * p.eps_prime * p.B * std::pow(D, -3.5));
    ++t.quadratures;
  }
  t.rep = fit_uniform_spline(D_lo, h, rep);
  t.att = fit_uniform_spline(D_lo, h, att);
  return t;
}

void vdw_eq2_table_energy(const TubeParams& p, const VdwEq2Table& t, double D, double& V, double& dV, double& d2V) {
  double r, dr, d2r, a, da, d2a;
  t.rep.eval(D, r, dr, d2r);
  t.att.eval(D, a, da, d2a);
  // (D^-q rho)'' = q (q+1) D^-q-2 rho - 2 q D^-q-1 rho' + D^-q rho''
  auto term = [D](double q, double f, double df, double d2f, double& v, double& dv, double& d2v) {
    const double pq = std::pow(D, -q);
    v = pq * f;
    dv = pq * (df - q * f / D);
    d2v = pq * (d2f - 2.0 * q * df / D + q * (q + 1.0) * f / (D * D));
  };
  double vr, dvr, d2vr, va, dva, d2va;
  term(9.5, r, dr, d2r, vr, dvr, d2vr);
  term(3.5, a, da, d2a, va, dva, d2va);
  const double fe = 4.0 * p.eps_prime;
  V = fe * (p.A * vr - p.B * va);
  dV = fe * (p.A * dvr - p.B * dva);
  d2V = fe * (p.A * d2vr - p.B * d2va);
}

}  // namespace cntdem
