#include "analysis/vibration_analysis.hpp"

#include <algorithm>
#include <cmath>

#include "params/constants.hpp"

namespace cntdem {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Least-squares fit of u ~ a cos(wt) + b sin(wt) + c at a fixed w: solves the
// 3x3 normal equations; returns the residual sum of squares.
double sinusoid_residual(const std::vector<double>& t, const std::vector<double>& u, double w, double* abc) {
  double M[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, r[3] = {0, 0, 0};
  const double t0 = t.front();  // a local time origin keeps w t small
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double ph = w * (t[k] - t0);
    const double g[3] = {std::cos(ph), std::sin(ph), 1.0};
    for (int i = 0; i < 3; ++i) {
      r[i] += g[i] * u[k];
      for (int j = 0; j < 3; ++j) M[i][j] += g[i] * g[j];
    }
  }
  // Gaussian elimination with partial pivoting (3x3, well conditioned for > 1 period).
  int p[3] = {0, 1, 2};
  for (int c = 0; c < 3; ++c) {
    int best = c;
    for (int i = c + 1; i < 3; ++i)
      if (std::abs(M[p[i]][c]) > std::abs(M[p[best]][c])) best = i;
    std::swap(p[c], p[best]);
    for (int i = c + 1; i < 3; ++i) {
      const double f = M[p[i]][c] / M[p[c]][c];
      for (int j = c; j < 3; ++j) M[p[i]][j] -= f * M[p[c]][j];
      r[p[i]] -= f * r[p[c]];
    }
  }
  double x[3];
  for (int c = 2; c >= 0; --c) {
    double s = r[p[c]];
    for (int j = c + 1; j < 3; ++j) s -= M[p[c]][j] * x[j];
    x[c] = s / M[p[c]][c];
  }
  double ss = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double ph = w * (t[k] - t0);
    const double e = u[k] - (x[0] * std::cos(ph) + x[1] * std::sin(ph) + x[2]);
    ss += e * e;
  }
  if (abc)
    for (int i = 0; i < 3; ++i) abc[i] = x[i];
  return ss;
}

}  // namespace

VibrationFit fit_vibration(const std::vector<double>& t, const std::vector<double>& u) {
  VibrationFit fit;
  fit.samples = static_cast<int>(t.size());
  if (t.size() != u.size() || t.size() < 8) {
    fit.why = "fewer than 8 samples";
    return fit;
  }
  double mean = 0;
  for (double v : u) mean += v;
  mean /= static_cast<double>(u.size());
  // upward crossings of u - mean, linearly interpolated between samples
  std::vector<double> up;
  for (std::size_t k = 1; k < u.size(); ++k) {
    const double a = u[k - 1] - mean, b = u[k] - mean;
    if (a < 0 && b >= 0) up.push_back(t[k - 1] + (t[k] - t[k - 1]) * (-a) / (b - a));
  }
  if (up.size() < 2) {
    fit.why = "less than one full period recorded (" + std::to_string(up.size()) + " upward zero crossings)";
    return fit;
  }
  fit.zero_crossing_frequency = static_cast<double>(up.size() - 1) / (up.back() - up.front());
  const double span = t.back() - t.front();
  // Scan +-20% around the crossing estimate, finer than the fit's resolution
  // (1/span), then golden-section search in the best cell.
  const double f0 = fit.zero_crossing_frequency;
  const int n_scan = 81;
  const double lo = 0.8 * f0, hi = 1.2 * f0, step = (hi - lo) / (n_scan - 1);
  int best = 0;
  double best_ss = 1e300;
  for (int i = 0; i < n_scan; ++i) {
    const double ss = sinusoid_residual(t, u, 2 * kPi * (lo + i * step), nullptr);
    if (ss < best_ss) {
      best_ss = ss;
      best = i;
    }
  }
  double a = lo + std::max(0, best - 1) * step, b = lo + std::min(n_scan - 1, best + 1) * step;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = sinusoid_residual(t, u, 2 * kPi * c, nullptr), fd = sinusoid_residual(t, u, 2 * kPi * d, nullptr);
  for (int it = 0; it < 200 && (b - a) > 1e-13 * f0; ++it) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = sinusoid_residual(t, u, 2 * kPi * c, nullptr);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = sinusoid_residual(t, u, 2 * kPi * d, nullptr);
    }
  }
  fit.frequency = 0.5 * (a + b);
  double abc[3];
  const double ss = sinusoid_residual(t, u, 2 * kPi * fit.frequency, abc);
  fit.amplitude = std::hypot(abc[0], abc[1]);
  fit.offset = abc[2];
  fit.periods = span * fit.frequency;
  fit.fit_rms_relative = fit.amplitude > 0 ? std::sqrt(ss / static_cast<double>(t.size())) / fit.amplitude : 0.0;
  if (fit.periods < 1.0) {
    fit.why = "less than one full period recorded";
    return fit;
  }
  fit.ok = true;
  return fit;
}

double euler_bernoulli_frequency(double EI, double mass_per_length, double L, bool clamped) {
  // first roots of cos(x) cosh(x) = -1 (clamped-free) and cos(x) cosh(x) = 1 (free-free)
  const double lambda = clamped ? 1.8751040687119611 : 4.7300407448627040;
  // EI/mu in eV A/amu; times 1 eV/(A amu) = 9648.5 A/ps^2 gives A^4/ps^2
  return lambda * lambda / (2 * kPi * L * L) * std::sqrt(EI / mass_per_length * constants::accel_A_ps2_per_eV_A_amu);
}

void TipSeries::add(double t, const std::vector<double>& x) {
  double d[3], da = 0;
  for (int c = 0; c < 3; ++c) {
    d[c] = x[3 * tip_ + c] - x0_[c];
    da += d[c] * axis_[c];
  }
  for (int c = 0; c < 3; ++c) d[c] -= da * axis_[c];  // transverse part
  if (!have_dir_) {
    const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    release_ = n;
    if (n > 0) {
      for (int c = 0; c < 3; ++c) dir_[c] = d[c] / n;
      have_dir_ = true;
    }
  }
  t_.push_back(t);
  u_.push_back(d[0] * dir_[0] + d[1] * dir_[1] + d[2] * dir_[2]);
}

}  // namespace cntdem
