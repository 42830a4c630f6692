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
  const Scene sc =
      parse_paper_scene(cntdem::testing::straight_tube_toml(50, "\"bonds\"", "[[stage]]\nsteps = 10\n"), "test");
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
      cntdem::testing::straight_tube_toml(50, "\"bonds\", \"vdw\", \"local_damping\"", "[[stage]]\nsteps = 10\n"),
      "test");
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
      cntdem::testing::straight_tube_toml(50, "\"bonds\", \"vdw\", \"local_damping\"", "[[stage]]\nsteps = 10\n"),
      "test");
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

// The run loop (run/run_loop.hpp) is the program's and the tests' one loop:
// its observers see frames at every frame_every steps and at each stage
// start, a check at every check_every steps (thermo lines where thermo_every
// divides the step), the final state once, and a relaxation stage ends by its
// stop criterion at a check.
TYPED_TEST(Pipeline, RunLoopObserversSeeTheScheduleAndTheStopCriterion) {
  const Scene sc = parse_paper_scene(
      cntdem::testing::straight_tube_toml(
          20, "\"bonds\", \"local_damping\"",
          "[[group]]\nname = \"end\"\ntube = \"t\"\nelements = [0, 0]\n"
          "[output]\nframe_every = 30\nthermo_every = 20\ncheck_every = 10\n"
          "[[stage]]\nname = \"shake\"\nsteps = 95\n"
          "[[stage.action]]\ntype = \"velocity\"\ngroup = \"end\"\nvalue = [\"0 A/ps\", \"0.5 A/ps\", \"0 A/ps\"]\n"
          "[[stage]]\nname = \"relax\"\nsteps = 100000\nuntil_max_force = \"0.05 eV/A\"\n"),
      "test");
  const HostSystem h = build_system(sc);
  Simulation<TypeParam> sim(sc, h);
  struct Count : RunObserver<TypeParam> {
    std::vector<long> frames, checks, logs;
    int finals = 0;
    bool wants_frames() const override { return true; }
    void frame(const Simulation<TypeParam>& s) override { frames.push_back(s.step_count()); }
    void check(const Simulation<TypeParam>&, const Thermo& t, const LoopCheck& c) override {
      checks.push_back(t.step);
      if (c.log) logs.push_back(t.step);
    }
    void final_thermo(const Simulation<TypeParam>&, const Thermo&) override { ++finals; }
  } count;
  const LoopSchedule sched = LoopSchedule::of(sc, false);
  EXPECT_EQ(sched.check_every, 10);
  RunLoop<TypeParam> loop(sim, sched);
  loop.observe(count);
  loop.run();
  const long end = sim.step_count();
  ASSERT_EQ(loop.stages().size(), 2u);
  EXPECT_EQ(loop.stages()[0]["ended_by"], "steps");
  EXPECT_EQ(loop.stages()[1]["ended_by"], "until_max_force");
  EXPECT_LT(end, 95 + 100000);
  EXPECT_EQ(end % 10, 0) << "the stop criterion is evaluated on the check grid";
  EXPECT_LT(sim.thermo().residual(), 0.05);
  // frames: every 30 steps, the second stage's start (step 95), the final state
  for (long f : count.frames) EXPECT_TRUE(f % 30 == 0 || f == 95 || f == end) << f;
  EXPECT_NE(std::find(count.frames.begin(), count.frames.end(), 95), count.frames.end());
  // checks: every 10 steps and each stage's first step; thermo lines every 20 and at stage starts
  for (long c : count.checks) EXPECT_TRUE(c % 10 == 0 || c == 95) << c;
  for (long l : count.logs) EXPECT_TRUE(l % 20 == 0 || l == 95) << l;
  EXPECT_EQ(count.checks.front(), 0);
  EXPECT_EQ(count.finals, 1);
}
