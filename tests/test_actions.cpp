// Group constraints and loads: a fixed element does not move; a prescribed
// velocity ramped linearly over a stage moves its group by exactly the
// integral of the ramp; a prescribed angular velocity turns its element by
// omega*t; a stage ends the previous stage's constraints.
#include <gtest/gtest.h>

#include <cmath>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

CNTDEM_BACKEND_TEST_SUITE(GroupActions);

TYPED_TEST(GroupActions, FixVelocityRampAndRelease) {
  const long n_steps = 1000;
  const std::string text = cntdem::testing::straight_tube_toml(
      10, "\"bonds\"",
      "[[group]]\nname = \"clamp\"\ntube = \"t\"\nelements = [0, 0]\n"
      "[[group]]\nname = \"tip\"\ntube = \"t\"\nelements = [-1, -1]\n"
      "[time]\ndt = \"5 fs\"\n"
      "[[stage]]\nname = \"pull\"\nsteps = 1000\n"
      "  [[stage.action]]\n  type = \"fix\"\n  group = \"clamp\"\n"
      "  [[stage.action]]\n  type = \"velocity\"\n  group = \"tip\"\n  value = [\"0.2 A/ps\", \"0 A/ps\", \"0 A/ps\"]\n"
      "  ramp = \"linear\"\n"
      "  [[stage.action]]\n  type = \"angular_velocity\"\n  group = \"tip\"\n"
      "  value = [\"0.01 rad/ps\", \"0 rad/ps\", \"0 rad/ps\"]\n"
      "[[stage]]\nname = \"free\"\nsteps = 10\n");
  const Scene sc = parse_paper_scene(text, "test");
  const HostSystem h = build_system(sc);
  Simulation<TypeParam> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  for (long k = 0; k < n_steps; ++k) sim.step();
  const HostState s = sim.download();
  const double dt = sim.dt();
  // step k moves the tip by v dt (k+1)/N: total v dt (N+1)/2
  const double expected = 0.2 * dt * (n_steps + 1) / 2.0;
  EXPECT_NEAR(s.x[3 * 9] - h.x[3 * 9], expected, 1e-9 * expected);
  EXPECT_NEAR(s.x[3 * 9 + 1], h.x[3 * 9 + 1], 1e-12);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(s.x[c], h.x[c]) << "clamped element moved";
  // the tip turned about x by omega t (no ramp)
  const double turn = 2 * std::atan2(s.q[4 * 9 + 1], s.q[4 * 9]);
  EXPECT_NEAR(turn, 0.01 * dt * n_steps, 1e-9);
  // the next stage releases both: the clamp now moves under the bond forces
  sim.begin_stage(sc.stages[1]);
  for (int k = 0; k < 10; ++k) sim.step();
  const HostState r = sim.download();
  EXPECT_GT(std::fabs(r.x[0] - h.x[0]), 1e-9);
}
