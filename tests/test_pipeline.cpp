// Only the effects a scene names are simulated: a bonds-only scene builds no
// cell list and runs no vdW or damping kernel; adding vdW adds exactly its
// kernels.
#include <gtest/gtest.h>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

CNTDEM_BACKEND_TEST_SUITE(Pipeline);

TYPED_TEST(Pipeline, BondsOnlySceneNeverBuildsACellList) {
  const Scene sc = parse_paper_scene(cntdem::testing::straight_tube_toml(50, "\"bonds\"", "[[stage]]\nsteps = 10\n"), "test");
  const HostSystem h = build_system(sc);
  Simulation<TypeParam> sim(sc, h);
  cntdem::testing::run_stages(sim);
  EXPECT_EQ(sim.pipeline(), std::vector<std::string>{"bonds"});
  EXPECT_EQ(sim.vdw(), nullptr);
  for (const auto& [label, e] : sim.timers().entries()) {
    EXPECT_EQ(label.find("vdw"), std::string::npos) << label;
    EXPECT_EQ(label.find("damped"), std::string::npos) << label;
  }
  EXPECT_TRUE(sim.timers().ran("bonds::parallel_bond"));
  EXPECT_TRUE(sim.timers().ran("integrate::leapfrog"));
}

TYPED_TEST(Pipeline, VdwSceneBuildsNeighborsAndDampingRunsItsKernel) {
  const Scene sc = parse_paper_scene(
      cntdem::testing::straight_tube_toml(50, "\"bonds\", \"vdw\", \"local_damping\"", "[[stage]]\nsteps = 10\n"), "test");
  const HostSystem h = build_system(sc);
  Simulation<TypeParam> sim(sc, h);
  cntdem::testing::run_stages(sim);
  EXPECT_EQ(sim.pipeline(), (std::vector<std::string>{"bonds", "vdw"}));
  EXPECT_TRUE(sim.timers().ran("vdw::neighbor_build"));
  EXPECT_EQ(sim.vdw()->neighbors().builds(), 1);  // nothing moved: built once
  EXPECT_TRUE(sim.timers().ran("integrate::leapfrog_damped"));
  EXPECT_FALSE(sim.timers().ran("integrate::leapfrog"));
}
