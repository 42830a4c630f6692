// Two parallel tubes released 6 A beyond their vdW equilibrium settle at the
// Eq. (1) equilibrium centre distance L0 = r (2 + D0).
#include <gtest/gtest.h>

#include "paper_scene.hpp"
#include "analysis/ring_analysis.hpp"
#include "backend_harness.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

CNTDEM_BACKEND_TEST_SUITE(TwoTubes);

TYPED_TEST(TwoTubes, SettleAtEq1Equilibrium) {
  const std::string text =
      "[scene]\nname = \"pair\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n"
      "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 21\n"
      "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 21\ncenter = [\"0 A\", \"30 A\", \"0 A\"]\n"
      "[[stage]]\nsteps = 100000\nmin_steps = 1000\nuntil_max_force = \"1e-6 eV/A\"\n";
  const Scene sc = parse_paper_scene(text, "test");
  const HostSystem h = build_system(sc);
  Simulation<TypeParam> sim(sc, h);
  cntdem::testing::run_stages(sim);
  const HostState s = sim.download();
  const double L = mean_pair_spacing(s.x, 0, 21, 21, 21);
  const double L0 = h.types[0].L0;
  // converged to 1e-6 eV/A against a well stiffness of ~3.6 eV/A^2: the
  // spacing is exact to ~1e-6 A; 0.1% allows for end effects of the chains
  EXPECT_NEAR(L, L0, 1e-3 * L0);
  EXPECT_LT(sim.thermo().energy("vdw"), 0.0);
}
