// The motion watch (kernels/motion_watch.hpp): each integrator's move checks how far the elements
// have gone from the neighbour list's build positions and raises a flag when one is over the list's
// criterion, so that the rebuild check needs no pass of its own. The flag must say what the check
// would decide by measuring for itself (so the list is rebuilt at the same steps and the run is the
// same bit for bit), for leapfrog, velocity Verlet and FIRE alike, and must never be used once
// something else has moved the elements (a box strain, a restore).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "backend_harness.hpp"
#include "paper_scene.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

// Two crossing tubes pulled together by vdW in a box periodic in x and y, with a thin skin so
// that the list is rebuilt several times; `stage` is the [[stage]] table's body.
std::string drifting_pair(const std::string& stage, const std::string& time = "") {
  return "[scene]\nname = \"watch\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n"
         "[model]\npreset = \"paper\"\n"
         "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 40\ncenter = [\"0 A\", \"0 A\", \"0 A\"]\n"
         "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 30\ncenter = [\"-95 A\", \"0 A\", \"25.5 A\"]\n"
         "direction = [0.5, 0.8660254, 0.0]\n"
         "[box]\nlo = [\"-100 A\", \"-100 A\", \"-60 A\"]\nhi = [\"300 A\", \"320 A\", \"60 A\"]\n"
         "periodic = [\"x\", \"y\"]\n[vdw]\nskin = \"0.5 A\"\n" +
         time + "[[stage]]\n" + stage;
}

// The three moves: leapfrog (the default), velocity Verlet, FIRE; each as (stage body, [time]).
struct Move {
  const char* name;
  std::string stage, time;
};
std::vector<Move> every_move(long steps) {
  const std::string n = "steps = " + std::to_string(steps) + "\n";
  return {{"leapfrog", n, ""},
          {"velocity_verlet", n, "[time]\nintegrator = \"velocity_verlet\"\n"},
          {"fire", n + "method = \"fire\"\n", ""}};
}

// The largest squared minimum-image distance of an element from the list's build positions,
// computed here on the host.
template <class E>
double host_max_displacement2(const Simulation<E>& sim) {
  const HostState now = sim.download();
  auto ref = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.vdw()->neighbors().build_positions());
  const BoxImage box(sim.state().box);
  double m = 0;
  for (int i = 0; i < sim.state().n; ++i) {
    double d[3];
    for (int c = 0; c < 3; ++c) d[c] = now.x[3 * i + c] - ref(i, c);
    box.minimum_image(d[0], d[1], d[2]);
    m = std::max(m, d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  }
  return m;
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(MoveMeasure);

// After every move the watch holds a flag for the coming step that says what the list's criterion
// says of the largest displacement computed on the host from the same positions; every raised flag
// is followed by a rebuild.
TYPED_TEST(MoveMeasure, TheMoveFlagsTheDisplacementSinceTheBuild) {
  using E = TypeParam;
  for (const Move& m : every_move(400)) {
    SCOPED_TRACE(m.name);
    const Scene sc = parse_paper_scene(drifting_pair(m.stage, m.time), "watch.toml");
    const HostSystem h = build_system(sc);
    Simulation<E> sim(sc, h);
    sim.begin_stage(sc.stages.front());
    double largest = 0;
    int raised = 0, compared = 0;
    for (int k = 0; k < 400; ++k) {
      sim.step();
      const MotionWatch<E>& w = sim.vdw()->motion();
      ASSERT_EQ(w.valid_for_step, sim.step_count()) << k;
      const double want2 = host_max_displacement2(sim);
      const RebuildCriterion c = sim.vdw()->neighbors().rebuild_criterion(sim.state());
      const bool flag = w.read();
      // (a device may fuse multiply-adds: a displacement within rounding of the skin may go either way)
      if (std::fabs(2.0 * std::sqrt(want2) + c.dL - c.skin) > 1e-9) {
        EXPECT_EQ(flag, c.exceeded(want2)) << k;
        ++compared;
      }
      largest = std::max(largest, want2);
      if (!flag) continue;
      ++raised;
      const long builds = sim.vdw()->neighbors().builds();
      sim.step();
      EXPECT_EQ(sim.vdw()->neighbors().builds(), builds + 1) << k;
      ++k;
    }
    EXPECT_GT(raised, 1);  // the list was rebuilt along the way: the reference moved,
    EXPECT_GT(compared, 300);
    EXPECT_GT(largest, 0.01);  // and the elements with it
  }
}

// The run with the measure the move took and the run whose check measures for itself rebuild at
// the same steps and end in the same state, bit for bit.
TYPED_TEST(MoveMeasure, MeasuredAndSelfMeasuredRunsAreTheSame) {
  using E = TypeParam;
  for (const Move& m : every_move(600)) {
    SCOPED_TRACE(m.name);
    const Scene sc = parse_paper_scene(drifting_pair(m.stage, m.time), "watch.toml");
    const HostSystem h = build_system(sc);
    Simulation<E> measured(sc, h), self(sc, h);
    self.measure_motion(false);
    cntdem::testing::run_stages(measured);
    cntdem::testing::run_stages(self);
    EXPECT_EQ(self.vdw()->motion().valid_for_step, -1);
    EXPECT_GT(measured.vdw()->neighbors().builds(), 1);
    EXPECT_EQ(measured.vdw()->neighbors().builds(), self.vdw()->neighbors().builds());
    const HostState a = measured.download(), b = self.download();
    for (std::size_t i = 0; i < a.x.size(); ++i) {
      ASSERT_EQ(a.x[i], b.x[i]) << i;
      ASSERT_EQ(a.v[i], b.v[i]) << i;
    }
  }
}

// A box strain moves every element after the move measured them; a restore replaces the
// positions: in each case the next check measures for itself.
TYPED_TEST(MoveMeasure, NothingElseMayHaveMovedTheElements) {
  using E = TypeParam;
  {
    const Scene sc = parse_paper_scene(
        drifting_pair("steps = 5\n[[stage.action]]\ntype = \"deform_box\"\naxis = \"x\"\nstrain = 0.01\n"), "w.toml");
    const HostSystem h = build_system(sc);
    Simulation<E> sim(sc, h);
    sim.begin_stage(sc.stages.front());
    sim.step();
    EXPECT_EQ(sim.vdw()->motion().valid_for_step, -1);
  }
  {
    const Scene sc = parse_paper_scene(drifting_pair("steps = 20\n"), "w.toml");
    const HostSystem h = build_system(sc);
    Simulation<E> sim(sc, h);
    sim.begin_stage(sc.stages.front());
    for (int k = 0; k < 5; ++k) sim.step();
    const io::CheckpointData c = sim.checkpoint();
    sim.step();
    ASSERT_EQ(sim.vdw()->motion().valid_for_step, 6);
    sim.restore(c, "memory");
    EXPECT_EQ(sim.vdw()->motion().valid_for_step, -1);
  }
}
