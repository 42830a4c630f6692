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
  sim.set_profiling(true);  // per-kernel records, which name what ran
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
  sim.set_profiling(true);
  cntdem::testing::run_stages(sim);
  EXPECT_EQ(sim.pipeline(), (std::vector<std::string>{"bonds", "vdw"}));
  EXPECT_TRUE(sim.timers().ran("vdw::neighbor_build"));
  EXPECT_EQ(sim.vdw()->neighbors().builds(), 1);  // nothing moved: built once
  EXPECT_TRUE(sim.timers().ran("integrate::leapfrog_damped"));
  EXPECT_FALSE(sim.timers().ran("integrate::leapfrog"));
}

// Without a profile nothing is timed per kernel (no fence, no clock): the
// per-kernel table stays empty and the run's results are the same bits.
TYPED_TEST(Pipeline, NoProfileMeansNoPerKernelTimingAndTheSameResults) {
  const Scene sc = parse_paper_scene(
      cntdem::testing::straight_tube_toml(50, "\"bonds\", \"vdw\", \"local_damping\"", "[[stage]]\nsteps = 10\n"), "test");
  const HostSystem h = build_system(sc);
  Simulation<TypeParam> plain(sc, h), profiled(sc, h);
  profiled.set_profiling(true);
  cntdem::testing::run_stages(plain);
  cntdem::testing::run_stages(profiled);
  EXPECT_TRUE(plain.timers().entries().empty());
  EXPECT_FALSE(profiled.timers().entries().empty());
  EXPECT_EQ(plain.download().x, profiled.download().x);
  EXPECT_EQ(plain.thermo().total(), profiled.thermo().total());
}
