#include "params/quadrature.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <vector>

namespace cntdem {
namespace {

// QUADPACK dqk21 abscissae/weights. xgk[1,3,5,7,9] are the 10-point Gauss nodes.
constexpr double xgk[11] = {
    0.995657163025808080735527280689003, 0.973906528517171720077964012084452, 0.930157491355708226001207180059508,
    0.865063366688984510732096688423493, 0.780817726586416897063717578345042, 0.679409568299024406234327365114874,
    0.562757134668604683339000099272694, 0.433395394129247190799265943165784, 0.294392862701460198131126603103866,
    0.148874338981631210884826001129720, 0.000000000000000000000000000000000};
constexpr double wgk[11] = {
    0.011694638867371874278064396062192, 0.032558162307964727478818972459390, 0.054755896574351996031381300244580,
    0.075039674810919952767043140916190, 0.093125454583697605535065465083366, 0.109387158802297641899210590325805,
    0.123491976262065851077600525478850, 0.134709217311473325928054001771707, 0.142775938577060080797094273138717,
    0.147739104901338491374841515972068, 0.149445554002916905664936468389821};
constexpr double wg[5] = {0.066671344308688137593568809893332, 0.149451349150580593145776339657697,
                          0.219086362515982043995534934228163, 0.269266719309996355091226921569469,
                          0.295524224714752870173892994651338};

struct Panel {
  double a, b, value, error;
  bool operator<(const Panel& o) const { return error < o.error; }  // max-heap on error
};

Panel eval_panel(const Integrand& f, double a, double b) {
  double g = 0.0;
  const double k = kronrod21_panel(f, a, b, &g);
  return {a, b, k, std::abs(k - g)};
}

QuadResult adaptive(const Integrand& f, const std::vector<double>& cuts, const QuadOptions& opt) {
  std::priority_queue<Panel> heap;
  QuadResult res;
  for (size_t i = 0; i + 1 < cuts.size(); ++i) {
    if (cuts[i + 1] == cuts[i]) continue;
    heap.push(eval_panel(f, cuts[i], cuts[i + 1]));
    res.evaluations += 21;
  }
  auto totals = [&heap](double& v, double& e) {
    // Re-sum from the panels (no running-sum drift). Copying the heap is cheap: <= max_intervals.
    v = 0.0;
    e = 0.0;
    auto copy = heap;
    while (!copy.empty()) {
      v += copy.top().value;
      e += copy.top().error;
      copy.pop();
    }
  };
  double value = 0.0, error = 0.0;
  totals(value, error);
  while (!heap.empty()) {
    if (error <= std::max(opt.abs_tol, opt.rel_tol * std::abs(value))) {
      res.converged = true;
      break;
    }
    if (static_cast<int>(heap.size()) >= opt.max_intervals) break;
    const Panel worst = heap.top();
    const double mid = 0.5 * (worst.a + worst.b);
    if (!(mid > worst.a && mid < worst.b)) break;  // interval at machine resolution
    heap.pop();
    const Panel l = eval_panel(f, worst.a, mid), r = eval_panel(f, mid, worst.b);
    res.evaluations += 42;
    value += l.value + r.value - worst.value;
    error += l.error + r.error - worst.error;
    heap.push(l);
    heap.push(r);
  }
  res.intervals = static_cast<int>(heap.size());
  totals(res.value, res.error);
  if (!res.converged) res.converged = res.error <= std::max(opt.abs_tol, opt.rel_tol * std::abs(res.value));
  return res;
}

}  // namespace

double kronrod21_panel(const Integrand& f, double a, double b, double* gauss10) {
  const double c = 0.5 * (a + b), h = 0.5 * (b - a);
  const double fc = f(c);
  double k = wgk[10] * fc, g = 0.0;  // the 10-point Gauss rule has no centre node
  for (int j = 0; j < 10; ++j) {
    const double dx = h * xgk[j];
    const double s = f(c - dx) + f(c + dx);
    k += wgk[j] * s;
    if (j % 2 == 1) g += wg[j / 2] * s;
  }
  if (gauss10) *gauss10 = g * h;
  return k * h;
}

QuadResult integrate_split(const Integrand& f, double a, double b, std::initializer_list<double> breakpoints,
                           const QuadOptions& opt) {
  if (a == b) {
    QuadResult r;
    r.converged = true;
    return r;
  }
  if (a > b) {
    QuadResult r = integrate_split(f, b, a, breakpoints, opt);
    r.value = -r.value;
    return r;
  }
  const bool inf_a = std::isinf(a), inf_b = std::isinf(b);
  if (inf_a || inf_b) {
    // Map to a finite interval; breakpoints are ignored for infinite ranges.
    if (inf_a && inf_b) {
      auto g = [&f](double t) {
        const double u = 1.0 - t * t;
        return f(t / u) * (1.0 + t * t) / (u * u);
      };
      return adaptive(g, {-1.0, 0.0, 1.0}, opt);
    }
    if (inf_b) {
      auto g = [&f, a](double t) {
        const double u = 1.0 - t;
        return f(a + t / u) / (u * u);
      };
      return adaptive(g, {0.0, 1.0}, opt);
    }
    auto g = [&f, b](double t) {
      const double u = 1.0 - t;
      return f(b - t / u) / (u * u);
    };
    return adaptive(g, {0.0, 1.0}, opt);
  }
  std::vector<double> cuts{a};
  for (double x : breakpoints)
    if (x > a && x < b) cuts.push_back(x);
  cuts.push_back(b);
  std::sort(cuts.begin(), cuts.end());
  return adaptive(f, cuts, opt);
}

QuadResult integrate(const Integrand& f, double a, double b, const QuadOptions& opt) {
  return integrate_split(f, a, b, {}, opt);
}

QuadResult integrate_2d(const std::function<double(double, double)>& f, double x0, double x1, double y0, double y1,
                        const QuadOptions& opt) {
  bool inner_ok = true;
  int inner_evals = 0;
  auto outer = [&](double x) {
    const QuadResult in = integrate([&](double y) { return f(x, y); }, y0, y1, opt);
    inner_ok = inner_ok && in.converged;
    inner_evals += in.evaluations;
    return in.value;
  };
  QuadResult r = integrate(outer, x0, x1, opt);
  r.converged = r.converged && inner_ok;
  r.evaluations += inner_evals;
  return r;
}

}  // namespace cntdem
