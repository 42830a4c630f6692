// deform_box: the box edge follows L_start (1 + strain) over the stage, the
// positions follow it affinely (remap = x) or stay (none); the neighbour list
// notices a box that changed under it (the vdW energy equals a fresh build's
// in the final box); a restart in the middle of a deformation continues bit
// for bit; a non-periodic axis or an ambiguous rate is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "backend_harness.hpp"
#include "paper_scene.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

// Two crossing tubes in a box periodic in x and y; stage 0 deforms x.
std::string strained_pair(const std::string& effects, const std::string& deform, long steps) {
  return "[scene]\nname = \"strain\"\neffects = [" + effects +
         "]\n[model]\npreset = \"paper\"\n"
         "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 40\ncenter = [\"0 A\", \"0 A\", \"0 A\"]\n"
         "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 30\ncenter = [\"-95 A\", \"0 A\", \"24.5 A\"]\n"
         "direction = [0.5, 0.8660254, 0.0]\n"
         "[box]\nlo = [\"-100 A\", \"-100 A\", \"-60 A\"]\nhi = [\"300 A\", \"320 A\", \"60 A\"]\n"
         "periodic = [\"x\", \"y\"]\n" +
         (effects.find("vdw") != std::string::npos ? "[vdw]\nskin = \"2 A\"\n" : "") +
         "[[stage]]\nsteps = " + std::to_string(steps) + "\n[[stage.action]]\ntype = \"deform_box\"\naxis = \"x\"\n" +
         deform;
}

}  // namespace

TEST(DeformBoxScene, NeedsAPeriodicAxisAndOneRate) {
  const auto refused = cntdem::testing::expect_scene_refused;
  std::string t = strained_pair("\"vdw\"", "strain = 0.1\n", 10);
  refused(t.replace(t.find("axis = \"x\""), 10, "axis = \"z\""), "stage[0].action[0].axis", "not periodic along z");
  refused(strained_pair("\"vdw\"", "strain = 0.1\nstrain_rate = \"1e-3 1/ps\"\n", 10), "stage[0].action[0].strain",
          "either");
  refused(strained_pair("\"vdw\"", "", 10), "stage[0].action[0].strain", "either");
  refused(strained_pair("\"vdw\"", "strain = 0.1\nremap = \"v\"\n", 10), "remap", "one of");
  const Scene ok = parse_paper_scene(strained_pair("\"vdw\"", "strain_rate = \"1e-3 1/ps\"\n", 10), "d.toml");
  EXPECT_TRUE(ok.output.stress);  // a strained box reports its stress
}

CNTDEM_BACKEND_TEST_SUITE(DeformBox);

// No forces act (no effect with forces): the positions move only with the box.
TYPED_TEST(DeformBox, PositionsFollowTheBoxAffinelyOrStay) {
  using E = TypeParam;
  for (const std::string remap : {"x", "none"}) {
    SCOPED_TRACE(remap);
    const Scene sc = parse_paper_scene(
        strained_pair("\"local_damping\"", "strain = 0.25\nremap = \"" + remap + "\"\n", 400), "test");
    const HostSystem h = build_system(sc);
    Simulation<E> sim(sc, h);
    cntdem::testing::run_stages(sim);
    EXPECT_NEAR(sim.state().box.length[0], 400.0 * 1.25, 1e-9);
    EXPECT_EQ(sim.state().box.length[1], 420.0);
    const HostState s = sim.download();
    for (int i = 0; i < h.n; i += 7) {
      const double want = remap == "x" ? -100 + (h.x[3 * i] + 100) * 1.25 : h.x[3 * i];
      EXPECT_NEAR(s.x[3 * i], want, 1e-9) << i;
      EXPECT_EQ(s.x[3 * i + 1], h.x[3 * i + 1]);
    }
  }
}

// With remap = none the tubes stay while the box shrinks under the list: two
// parallel tubes 58 A apart across the x edge (out of the list's 52.8 A
// reach) come into vdW range only through the shorter image distance, with no
// element having moved. The energy then is a fresh list's in the final box.
std::string tubes_across_the_edge(double box_hi_x) {
  return "[scene]\nname = \"edge\"\neffects = [\"vdw\", \"local_damping\"]\n[model]\npreset = \"paper\"\n"
         "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 20\ncenter = [\"-90 A\", \"0 A\", \"0 A\"]\n"
         "direction = [0.0, 1.0, 0.0]\n"
         "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 20\ncenter = [\"252 A\", \"0 A\", \"0 A\"]\n"
         "direction = [0.0, 1.0, 0.0]\n"
         "[box]\nlo = [\"-100 A\", \"-100 A\", \"-60 A\"]\nhi = [\"" +
         std::to_string(box_hi_x) +
         " A\", \"320 A\", \"60 A\"]\nperiodic = [\"x\", \"y\"]\n[vdw]\nskin = \"2 A\"\n"
         "[[stage]]\nsteps = 100\n[[stage.action]]\ntype = \"deform_box\"\naxis = \"x\"\nstrain = -0.025\n"
         "remap = \"none\"\n";
}

TYPED_TEST(DeformBox, NeighbourListFollowsTheBox) {
  using E = TypeParam;
  const Scene sc = parse_paper_scene(tubes_across_the_edge(300), "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  sim.compute_forces();
  EXPECT_EQ(sim.thermo().energy("vdw"), 0.0);  // out of range at the start
  cntdem::testing::run_stages(sim);
  sim.compute_forces();
  const double e_run = sim.thermo().energy("vdw");
  EXPECT_NEAR(sim.state().box.length[0], 390.0, 1e-9);
  const Scene fresh_scene = parse_paper_scene(tubes_across_the_edge(290), "test");
  HostSystem fh = build_system(fresh_scene);
  const HostState s = sim.download();
  fh.x = s.x, fh.q = s.q;
  Simulation<E> fresh(fresh_scene, fh);
  fresh.compute_forces();
  EXPECT_LT(e_run, -0.01);  // in the tail of the law, 48 A apart
  EXPECT_NEAR(e_run, fresh.thermo().energy("vdw"), 1e-9 * std::fabs(e_run));
}

// A checkpoint halfway through the deformation (box, the stage's start box and
// the list's build box restored) continues to the same bits.
TYPED_TEST(DeformBox, RestartWhileDeformingIsBitwise) {
  using E = TypeParam;
  const Scene sc =
      parse_paper_scene(strained_pair("\"bonds\", \"vdw\", \"local_damping\"", "strain = 0.05\n", 1500), "test");
  const auto run = cntdem::testing::run_straight_and_split<E>(sc, build_system(sc), 800, 1500);
  auto& straight = *run.straight;
  auto& resumed = *run.resumed;
  EXPECT_EQ(resumed.download().x, straight.download().x);
  EXPECT_EQ(resumed.state().box.length[0], straight.state().box.length[0]);
  EXPECT_EQ(resumed.thermo().energy("vdw"), straight.thermo().energy("vdw"));
}
