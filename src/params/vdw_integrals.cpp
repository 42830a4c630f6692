#include "params/vdw_integrals.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "params/constants.hpp"
#include "params/tube_params.hpp"

namespace cntdem {
namespace {

double beta_half(double q) {  // Beta(1/2, q) = Gamma(1/2) Gamma(q) / Gamma(q + 1/2)
  return std::exp(std::lgamma(0.5) + std::lgamma(q) - std::lgamma(q + 0.5));
}

// int_{-X}^{X} (t^2 + x^2)^-n dx for n = 3 and n = 6, by the standard upward recurrence
//   J_{k+1} = [2X/(t^2+X^2)^k + (2k-1) J_k] / (2k t^2),  J_1 = 2 atan(X/t)/t;
// every term is positive, so it is stable for any t/X.
void x_integrals_segment(double t, double X, double& J3, double& J6) {
  const double t2 = t * t, s = t2 + X * X;
  double J = 2.0 * std::atan(X / t) / t;
  double sk = s;  // (t^2+X^2)^k
  for (int k = 1; k < 6; ++k) {
    J = (2.0 * X / sk + (2.0 * k - 1.0) * J) / (2.0 * k * t2);
    sk *= s;
    if (k == 2) J3 = J;
  }
  J6 = J;
}

// Whole line: int_R (t^2+x^2)^-n dx = sqrt(pi) Gamma(n-1/2)/Gamma(n) t^(1-2n): 3pi/8 t^-5, 63pi/256 t^-11.
void x_integrals_infinite(double t, double& J3, double& J6) {
  const double it = 1.0 / t, it2 = it * it, it5 = it2 * it2 * it;
  J3 = (3.0 * constants::pi / 8.0) * it5;
  J6 = (63.0 * constants::pi / 256.0) * it5 * it5 * it;
}

}  // namespace

double vdw_plane_integral(double p, bool full_2d, double rel_tol) {
  QuadOptions opt;
  opt.rel_tol = rel_tol;
  const double inf = std::numeric_limits<double>::infinity();
  QuadResult r;
  if (full_2d) {
    r = integrate_2d(
        [p](double t1, double t2) {
          const double c = 1.0 + t1 * t1;
          return std::pow(t2 * t2 + c * c, -p);
        },
        -inf, inf, -inf, inf, opt);
  } else {
    const double k = beta_half(p - 0.5);  // t2 integral: c^(1-2p) * Beta(1/2, p-1/2), c = 1 + t1^2
    r = integrate([p, k](double t1) { return k * std::pow(1.0 + t1 * t1, 1.0 - 2.0 * p); }, -inf, inf, opt);
  }
  if (!r.converged) throw std::runtime_error("vdw_plane_integral: quadrature did not converge");
  return r.value;
}

double vdw_plane_integral_closed_form(double p) { return beta_half(p - 0.5) * beta_half(2.0 * p - 1.5); }

double vdw_a_constant() {
  static const double a = vdw_plane_integral(11.0 / 2.0);
  return a;
}
double vdw_B_constant() {
  static const double B = vdw_plane_integral(5.0 / 2.0);
  return B;
}

double vdw_energy_eq1(const TubeParams& p, double D) {
  return 4.0 * p.eps_prime * (p.A / std::pow(D, 9.5) - p.B / std::pow(D, 3.5));
}
double vdw_dVdD_eq1(const TubeParams& p, double D) {
  return 4.0 * p.eps_prime * (-9.5 * p.A / std::pow(D, 10.5) + 3.5 * p.B / std::pow(D, 4.5));
}
double vdw_force_eq1(const TubeParams& p, double L) {
  return -vdw_dVdD_eq1(p, L / p.tube_radius - 2.0) / p.tube_radius;
}
double vdw_D0_eq1(double A, double B) { return std::pow(9.5 * A / (3.5 * B), 1.0 / 6.0); }

Eq2Result vdw_eq2(const TubeParams& p, double L, const Eq2Options& opt) {
  const double r = p.tube_radius, X = 0.5 * p.spacing;
  if (!(L > 2.0 * r)) throw std::invalid_argument("vdw_eq2: needs L > 2r (non-overlapping tubes)");
  const double s6 = std::pow(p.sigma, 6), s12 = s6 * s6;
  const bool seg = opt.x_range == Eq2XRange::Segment;
  QuadOptions qo;
  qo.rel_tol = opt.rel_tol;
  Eq2Result out;
  out.converged = true;
  // Surface angle widths of the peak at theta = 0 (Appendix: theta1 ~ sqrt(D), theta2 ~ D);
  // used only as starting breakpoints for the adaptive search.
  const double D = L / r - 2.0;
  const double w1 = std::min(1.0, std::sqrt(D));
  for (int part = 0; part < 2; ++part) {  // 0: repulsion (sigma^12 term), 1: attraction (sigma^6)
    auto inner = [&](double th1) {
      const double l = std::sqrt(r * r + L * L - 2.0 * r * L * std::cos(th1));  // point on tube 1 -> axis 2
      const double w2 = std::min(1.0, (l - r) / std::sqrt(r * l));
      auto f = [&](double th2) {
        const double t = std::sqrt(std::max(r * r + l * l - 2.0 * r * l * std::cos(th2), 0.0));
        double J3 = 0, J6 = 0;
        if (seg)
          x_integrals_segment(t, X, J3, J6);
        else
          x_integrals_infinite(t, J3, J6);
        return part == 0 ? s12 * J6 : s6 * J3;
      };
      const QuadResult q = integrate_split(f, 0.0, constants::pi, {w2, 4.0 * w2}, qo);
      out.converged = out.converged && q.converged;
      out.evaluations += q.evaluations;
      return q.value;
    };
    const QuadResult q = integrate_split(inner, 0.0, constants::pi, {w1, 3.0 * w1}, qo);
    out.converged = out.converged && q.converged;
    // 4 eps * rho^2 r^2 T, times 4 for theta1 -> -theta1 and theta2 -> -theta2 symmetry.
    const double pref = 16.0 * p.epsilon * p.rho_c * p.rho_c * r * r * p.spacing;
    (part == 0 ? out.repulsion : out.attraction) = pref * q.value;
    out.error += pref * q.error;
  }
  out.value = out.repulsion - out.attraction;
  return out;
}

double vdw_energy_eq2(const TubeParams& p, double L, Eq2XRange x_range) {
  Eq2Options opt;
  opt.x_range = x_range;
  const Eq2Result r = vdw_eq2(p, L, opt);
  if (!r.converged) throw std::runtime_error("vdw_energy_eq2: quadrature did not converge");
  return r.value;
}

}  // namespace cntdem
