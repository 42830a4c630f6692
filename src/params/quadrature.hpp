// Globally adaptive Gauss-Kronrod (G10/K21, QUADPACK's qk21 rule) 1-D integrator.
// Re-entrant (no static state), so an integrand may itself call integrate(): that is how
// the 2-D Appendix constants and the 3-D Eq. (2) surface integral are done.
#pragma once

#include <functional>
#include <initializer_list>

namespace cntdem {

struct QuadOptions {
  double rel_tol = 1e-10;  // stop when error <= max(abs_tol, rel_tol*|value|)
  double abs_tol = 0.0;
  int max_intervals = 4000;  // bisections before giving up (result flagged not converged)
};

struct QuadResult {
  double value = 0.0;
  double error = 0.0;  // estimated absolute error (sum of per-interval |K21 - G10|)
  int evaluations = 0;
  int intervals = 0;
  bool converged = false;
};

using Integrand = std::function<double(double)>;

// Integrate f over [a, b]; a and/or b may be +-infinity (mapped onto a finite interval by
// x = a + t/(1-t), or x = t/(1-t^2) for the whole line). a > b gives the negated integral.
QuadResult integrate(const Integrand& f, double a, double b, const QuadOptions& opt = {});

// Same, splitting [a, b] first at the given interior points (e.g. where the integrand is
// sharply peaked) so the adaptive search starts from a good partition.
QuadResult integrate_split(const Integrand& f, double a, double b, std::initializer_list<double> breakpoints,
                           const QuadOptions& opt = {});

// Nested 2-D convenience: int_{x0}^{x1} int_{y0}^{y1} f(x,y) dy dx, inner tolerance = outer.
QuadResult integrate_2d(const std::function<double(double, double)>& f, double x0, double x1, double y0, double y1,
                        const QuadOptions& opt = {});

// One K21 panel on [a, b] (no adaptivity); exposed for the exactness tests.
double kronrod21_panel(const Integrand& f, double a, double b, double* gauss10 = nullptr);

}  // namespace cntdem
