// Ring geometry on synthetic rings with known radius and overlap.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/ring_analysis.hpp"

using namespace cntdem;

TEST(RingAnalysis, RecoversRadiusAndOverlapOfAHelixLoop) {
  const double R = 700.0, T = 5.06, gap = 24.0;
  const int n = 1000;
  const double turning = n * T / R;  // > 2 pi
  std::vector<double> x;
  for (int i = 0; i < n; ++i) {
    const double phi = i * T / R;
    x.insert(x.end(), {R * std::cos(phi), R * std::sin(phi), gap * phi / (2 * M_PI)});
  }
  std::vector<int> contacts(n, 0);
  const RingAnalysis r = analyze_ring(x, 0, n, T, contacts);
  EXPECT_NEAR(r.radius, R, 0.3);  // the rise tilts the fit plane slightly
  EXPECT_NEAR(r.max_local_curvature, 1.0 / R, 1e-3 / R);
  EXPECT_NEAR(r.turning_angle, turning - T / R, 1e-3);
  EXPECT_NEAR(r.overlap_length, (turning - T / R - 2 * M_PI) * R, 1.0);
  EXPECT_FALSE(r.closed);  // no vdW contact recorded
}

TEST(RingAnalysis, PairSpacingOfParallelLines) {
  std::vector<double> x;
  for (int i = 0; i < 20; ++i) x.insert(x.end(), {5.0 * i, 0.0, 0.0});
  for (int i = 0; i < 20; ++i) x.insert(x.end(), {5.0 * i, 23.9, 0.0});
  EXPECT_NEAR(mean_pair_spacing(x, 0, 20, 20, 20), 23.9, 1e-12);
}
