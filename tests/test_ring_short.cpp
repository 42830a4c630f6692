// The paper's ring scene, shortened: bending accumulates bond energy, the
// ends come into vdW contact, and once released the damped relaxation lowers
// the total energy while everything stays finite.
#include <gtest/gtest.h>

#include <cmath>

#include "analysis/ring_analysis.hpp"
#include "backend_harness.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

CNTDEM_BACKEND_TEST_SUITE(RingShort);

TYPED_TEST(RingShort, BendsClosesAndRelaxesDownhill) {
  Scene sc = builtin_ring_scene();
  ASSERT_EQ(sc.stages.size(), 3u);  // bend, slide, settle
  sc.stages[1].steps = 3000;        // a short look at the relaxation
  sc.stages[1].until_max_force = 0;
  const HostSystem h = build_system(sc);
  Simulation<TypeParam> sim(sc, h);

  sim.begin_stage(sc.stages[0]);
  for (long k = 0; k < sc.stages[0].steps; ++k) sim.step();
  sim.compute_forces();
  sim.check_health();
  const Thermo bent = sim.thermo();
  // bending energy of a circle of the bent contour: EI L (2 pi / (L - overlap))^2 / 2
  const TubeParams& p = h.types[0];
  const double contour = 999 * p.spacing, overlap = 300.0;
  const double kappa = 2 * M_PI / (contour - overlap);
  const double expected_bend = 0.5 * p.bending_stiffness * kappa * kappa * contour;
  EXPECT_NEAR(bent.energy("bond"), expected_bend, 0.03 * expected_bend);
  EXPECT_LT(bent.energy("vdw"), -10.0);  // the overlapping ends attract

  const HostState s = sim.download();
  const RingAnalysis r = analyze_ring(s.x, 0, h.n, p.spacing, s.vdw_choice_count);
  EXPECT_TRUE(r.closed);
  EXPECT_NEAR(r.overlap_length, overlap, 0.1 * overlap);

  sim.begin_stage(sc.stages[1]);
  double e_prev = bent.total();
  for (int chunk = 0; chunk < 3; ++chunk) {
    for (int k = 0; k < 1000; ++k) sim.step();
    sim.compute_forces();
    sim.check_health();
    const double e = sim.thermo().total();
    EXPECT_LT(e, e_prev) << "after " << (chunk + 1) * 1000 << " relaxation steps";
    e_prev = e;
  }
}
