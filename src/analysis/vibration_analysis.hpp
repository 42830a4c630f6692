#pragma once
// Free vibration of a beam: the first bending frequency from a tip time
// series, and the Euler-Bernoulli value to compare it with.
#include <array>
#include <string>
#include <vector>

namespace cntdem {

struct VibrationFit {
  bool ok = false;
  std::string why;                     // when !ok: what was missing
  double frequency = 0;                // 1/ps, least-squares sinusoid fit
  double zero_crossing_frequency = 0;  // 1/ps, from the first and last upward crossings
  double amplitude = 0;                // of the fitted sinusoid (units of u)
  double offset = 0;                   // mean of the fitted sinusoid
  double periods = 0;                  // record length in fitted periods
  double fit_rms_relative = 0;         // rms residual of the fit / amplitude
  int samples = 0;
};

// Dominant frequency of u(t) (t increasing). The upward zero crossings of
// u - mean give a first estimate; the frequency is then the one whose
// sinusoid A cos(wt) + B sin(wt) + C fits u best in least squares (unbiased
// for a pure sinusoid, and insensitive to small higher-mode content that
// shifts single crossings). Needs at least one full period.
VibrationFit fit_vibration(const std::vector<double>& t, const std::vector<double>& u);

// First bending frequency (1/ps) of a uniform Euler-Bernoulli beam of length L
// (A), bending stiffness EI (eV A) and mass per length (amu/A), metal units:
// f = lambda^2 / (2 pi L^2) sqrt(EI / mu), lambda = 1.8751 clamped-free,
// 4.7300 free-free.
double euler_bernoulli_frequency(double EI, double mass_per_length, double L, bool clamped);

// Tip displacement of a tube, sampled during a run. The signal is the
// displacement of the tip element from its position as built, projected on
// the direction of the first sample's transverse displacement (the release
// deflection), so it is signed and one-dimensional.
class TipSeries {
 public:
  TipSeries(int tip, std::array<double, 3> x0, std::array<double, 3> axis) : tip_(tip), x0_(x0), axis_(axis) {}
  // x: all element centres (n*3) at time t (ps)
  void add(double t, const std::vector<double>& x);
  const std::vector<double>& times() const { return t_; }
  const std::vector<double>& displacements() const { return u_; }
  double release_deflection() const { return release_; }

 private:
  int tip_;
  std::array<double, 3> x0_, axis_, dir_{0, 0, 0};
  bool have_dir_ = false;
  double release_ = 0;
  std::vector<double> t_, u_;
};

}  // namespace cntdem
