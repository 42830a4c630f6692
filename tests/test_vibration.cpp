// First bending frequency: the fit of a tip time series (synthetic signals),
// the Euler-Bernoulli formula, and a free cantilever chain whose measured
// frequency must equal the chain's own linear normal mode (an Eigen
// eigenproblem of the same springs and masses) and sit just below
// Euler-Bernoulli (the elements' rotary inertia and the shear springs).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "paper_scene.hpp"
#include "analysis/vibration_analysis.hpp"
#include "analysis/vibration_report.hpp"
#include "backend_harness.hpp"
#include "params/constants.hpp"
#include "run/runner.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

std::vector<double> grid(double t_end, int n) {
  std::vector<double> t(n);
  for (int k = 0; k < n; ++k) t[k] = t_end * k / (n - 1);
  return t;
}

// A clamped `n`-element tube, preloaded at the tip, then released undamped.
std::string vibration_scene(int n, long swing_steps) {
  return "[scene]\nname = \"vibration-test\"\neffects = [\"bonds\", \"local_damping\"]\nanalysis = \"vibration\"\n"
         "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = " +
         std::to_string(n) +
         "\n"
         "[[group]]\nname = \"clamp\"\ntube = \"t\"\nelements = [0, 0]\n"
         "[[group]]\nname = \"tip\"\ntube = \"t\"\nelements = [-1, -1]\n"
         "[[stage]]\nname = \"preload\"\nsteps = 100000\nmin_steps = 500\nuntil_max_force = \"1e-4 eV/A\"\n"
         "  [[stage.action]]\n  type = \"fix\"\n  group = \"clamp\"\n"
         "  [[stage.action]]\n  type = \"force\"\n  group = \"tip\"\n  value = [\"0 eV/A\", \"0.02 eV/A\", \"0 "
         "eV/A\"]\n"
         "[[stage]]\nname = \"swing\"\nsteps = " +
         std::to_string(swing_steps) +
         "\n"
         "  [stage.damping]\n  local_alpha = 0\n"
         "  [[stage.action]]\n  type = \"fix\"\n  group = \"clamp\"\n"
         "[output]\nthermo_every = 20\n";
}

// Lowest frequency (1/ps) of the linearised chain: per bond, bending moment
// k_n I_b (th_j - th_i) and shear force k_s A ((w_j - w_i) - T (th_i + th_j)/2);
// every element carries m and I; element 0 clamped.
double chain_first_frequency(const TubeParams& p, int n) {
  const int dofs = 2 * n;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(dofs, dofs);
  const double kb = p.kn * p.bend_inertia, ks = p.ks * p.area, T = p.spacing;
  for (int e = 0; e + 1 < n; ++e) {
    const int idx[4] = {2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3};
    const double b[4] = {-1, -T / 2, 1, -T / 2};  // shear strain row
    const double c[4] = {0, -1, 0, 1};            // relative rotation row
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) K(idx[i], idx[j]) += ks * b[i] * b[j] + kb * c[i] * c[j];
  }
  const int free = dofs - 2;
  Eigen::VectorXd inv_sqrt_m(free);
  for (int i = 0; i < free; ++i) inv_sqrt_m(i) = 1.0 / std::sqrt(i % 2 == 0 ? p.mass : p.inertia);
  const Eigen::MatrixXd A = inv_sqrt_m.asDiagonal() * K.bottomRightCorner(free, free) * inv_sqrt_m.asDiagonal();
  const double w2 = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A).eigenvalues().minCoeff();
  return std::sqrt(w2 * constants::accel_A_ps2_per_eV_A_amu) / (2 * M_PI);
}

}  // namespace

TEST(VibrationFit, PureSinusoidExactly) {
  const double f = 0.0173;
  const auto t = grid(4.3 / f, 500);
  std::vector<double> u;
  for (double x : t) u.push_back(0.3 + 1.7 * std::cos(2 * M_PI * f * x + 0.4));
  const VibrationFit fit = fit_vibration(t, u);
  ASSERT_TRUE(fit.ok) << fit.why;
  EXPECT_NEAR(fit.frequency, f, 1e-9 * f);  // unbiased for a pure sinusoid: only the search tolerance
  EXPECT_NEAR(fit.amplitude, 1.7, 1e-6);
  EXPECT_NEAR(fit.offset, 0.3, 1e-6);
  EXPECT_NEAR(fit.periods, 4.3, 1e-3);
  EXPECT_LT(fit.fit_rms_relative, 1e-8);
  // crossings interpolate linearly between samples (~116 per period): close, not exact
  EXPECT_NEAR(fit.zero_crossing_frequency, f, 1e-3 * f);
}

TEST(VibrationFit, HigherModeAndNoiseBarelyMoveIt) {
  // a cantilever's second mode (6.27 f1) at 3% and 1% noise (fixed LCG)
  const double f = 0.02;
  const auto t = grid(4.1 / f, 800);
  std::vector<double> u;
  unsigned s = 12345;
  for (double x : t) {
    s = 1664525u * s + 1013904223u;
    const double noise = (static_cast<double>(s >> 8) / 16777216.0 - 0.5) * 0.02;
    u.push_back(std::cos(2 * M_PI * f * x) + 0.03 * std::cos(2 * M_PI * 6.267 * f * x + 1.0) + noise);
  }
  const VibrationFit fit = fit_vibration(t, u);
  ASSERT_TRUE(fit.ok) << fit.why;
  EXPECT_NEAR(fit.frequency, f, 1e-3 * f);
  EXPECT_NEAR(fit.amplitude, 1.0, 0.01);
}

TEST(VibrationFit, RefusesLessThanAPeriod) {
  const auto t = grid(0.6 / 0.01, 100);
  std::vector<double> u;
  for (double x : t) u.push_back(std::sin(2 * M_PI * 0.01 * x));
  const VibrationFit fit = fit_vibration(t, u);
  EXPECT_FALSE(fit.ok);
  EXPECT_FALSE(fit.why.empty());
  EXPECT_FALSE(fit_vibration({0, 1, 2}, {0, 1, 0}).ok);
}

TEST(VibrationFit, EulerBernoulliFormula) {
  // paper tube, 40 bonds: lambda^2/(2 pi L^2) sqrt(EI/mu), evaluated independently
  // (numpy) as 0.0194827453168 1/ps; free-free / clamped-free = (4.7300/1.8751)^2
  const double f = euler_bernoulli_frequency(1.2e5, 2880.0 / 5.06, 40 * 5.06, true);
  EXPECT_NEAR(f, 0.0194827453168, 1e-11);
  EXPECT_NEAR(euler_bernoulli_frequency(1.2e5, 2880.0 / 5.06, 40 * 5.06, false) / f,
              std::pow(4.7300407448627040 / 1.8751040687119611, 2), 1e-12);
}

CNTDEM_BACKEND_TEST_SUITE(Vibration);

TYPED_TEST(Vibration, CantileverSwingsAtTheChainsNormalMode) {
  const int n = 21;
  const Scene sc = parse_paper_scene(vibration_scene(n, 9000), "vibration-test");
  const HostSystem h = build_system(sc);
  Simulation<TypeParam> sim(sc, h);
  auto series = vibration_series_for(sc, h);
  ASSERT_TRUE(series.has_value());
  for (std::size_t k = 0; k < sc.stages.size(); ++k) {
    const auto& st = sc.stages[k];
    sim.begin_stage(st);
    for (long i = 0; i < st.steps; ++i) {
      sim.compute_forces();
      if (k == 0 && i >= st.min_steps && i % 50 == 0 && sim.thermo().residual() < st.until_max_force) break;
      if (k == 1 && i % 20 == 0) series->add(sim.time(), sim.download().x);
      sim.advance();
    }
  }
  const nlohmann::json rec = vibration_record(sc, h, *series);
  ASSERT_TRUE(rec["ok"].get<bool>()) << rec.dump(1);
  EXPECT_EQ(rec["boundary"], "clamped-free");
  const double f = rec["frequency_per_ps"], f_eb = rec["euler_bernoulli_frequency_per_ps"];
  EXPECT_GT(rec["periods_recorded"].get<double>(), 4.0);
  // Linear chain theory, same springs and masses. Residual sources: the
  // leapfrog's (w dt)^2/24 ~ 1e-7, the amplitude (deflection/L ~ 0.5%),
  // higher-mode content in the fit (~1e-4, see the synthetic test).
  const double f_chain = chain_first_frequency(h.types[0], n);
  EXPECT_NEAR(f, f_chain, 1e-3 * f_chain);
  // Below Euler-Bernoulli: rotary inertia I = (2/5) m R^2 per element and
  // shear; the linear chain puts this 20-bond beam about 12% low.
  EXPECT_LT(f, f_eb);
  EXPECT_NEAR(f / f_eb, f_chain / f_eb, 1e-3);
  EXPECT_GT(f / f_eb, 0.8);
}
