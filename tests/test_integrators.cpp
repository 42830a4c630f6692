// Time integration and relaxation: velocity Verlet follows leapfrog's
// trajectory with velocities at full steps and converges at second order;
// FIRE (with rotations) relaxes to a lower residual than damped dynamics in
// the same number of steps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "paper_scene.hpp"
#include "analysis/ring_analysis.hpp"
#include "backend_harness.hpp"
#include "dynamics_fixtures.hpp"

using namespace cntdem;
using namespace cntdem::testing;

namespace {

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t k = 0; k < a.size(); ++k) m = std::max(m, std::fabs(a[k] - b[k]));
  return m;
}

// State after `t_end` of free bending vibration with step dt.
template <class E>
HostState vibrate(const std::string& formulation, const std::string& integrator, double dt_fs, double t_end_ps,
                  double& energy_out) {
  char time_lines[128];
  std::snprintf(time_lines, sizeof time_lines, "dt = \"%.17g fs\"\nintegrator = \"%s\"", dt_fs, integrator.c_str());
  const Scene sc = free_tube_scene(10, formulation, time_lines);
  HostSystem h = build_system(sc);
  set_bending_velocity(h, 40.0);
  Simulation<E> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  const long steps = std::lround(t_end_ps / sim.dt());
  for (long k = 0; k < steps; ++k) sim.step();
  sim.compute_forces();
  energy_out = full_step_energy(sim);
  HostState s = sim.download();
  // leapfrog: report full-step velocities, as velocity Verlet does
  if (integrator == "leapfrog")
    for (int i = 0; i < h.n; ++i)
      for (int c = 0; c < 3; ++c) s.v[3 * i + c] += 0.5 * sim.dt() * kAccel * s.force[3 * i + c] / h.mass[i];
  return s;
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(VelocityVerlet);

TYPED_TEST(VelocityVerlet, FollowsLeapfrogTrajectoryWithFullStepVelocities) {
  for (const char* f : {"incremental", "total"}) {
    double e_lf, e_vv;
    const HostState lf = vibrate<TypeParam>(f, "leapfrog", 9.0, 1.8, e_lf);
    const HostState vv = vibrate<TypeParam>(f, "velocity_verlet", 9.0, 1.8, e_vv);
    // the same scheme for positions; only the order of the velocity sums differs
    EXPECT_LT(max_abs_diff(lf.x, vv.x), 1e-9) << f;
    EXPECT_LT(max_abs_diff(lf.q, vv.q), 1e-11) << f;
    EXPECT_LT(max_abs_diff(lf.v, vv.v), 1e-9) << f;
    EXPECT_NEAR(e_lf, e_vv, 1e-9 * std::fabs(e_vv)) << f;
  }
}

TYPED_TEST(VelocityVerlet, SecondOrderConvergence) {
  // dt, dt/2, dt/4, dt/8 to the same time: successive differences of the
  // final positions and full-step velocities shrink by 4 at second order
  std::vector<HostState> runs;
  double e;
  for (double dt : {8.0, 4.0, 2.0, 1.0}) runs.push_back(vibrate<TypeParam>("total", "velocity_verlet", dt, 0.96, e));
  for (int k = 0; k + 2 < 4; ++k) {
    const double rx = max_abs_diff(runs[k].x, runs[k + 1].x) / max_abs_diff(runs[k + 1].x, runs[k + 2].x);
    const double rv = max_abs_diff(runs[k].v, runs[k + 1].v) / max_abs_diff(runs[k + 1].v, runs[k + 2].v);
    const double rw =
        max_abs_diff(runs[k].omega, runs[k + 1].omega) / max_abs_diff(runs[k + 1].omega, runs[k + 2].omega);
    EXPECT_NEAR(rx, 4.0, 0.4) << "positions, refinement " << k;
    EXPECT_NEAR(rv, 4.0, 0.4) << "velocities, refinement " << k;
    EXPECT_NEAR(rw, 4.0, 0.4) << "spins, refinement " << k;
  }
}

TEST(SceneKeys, IntegratorFormulationAndFireAreValidated) {
  const std::string base = straight_tube_toml(5, "\"bonds\"");
  EXPECT_THROW(parse_paper_scene(base + "[time]\nintegrator = \"rk4\"\n[[stage]]\nsteps = 1\n", "t.toml"), SceneError);
  EXPECT_THROW(parse_paper_scene(base + "[bonds]\nformulation = \"exact\"\n[[stage]]\nsteps = 1\n", "t.toml"),
               SceneError);
  EXPECT_THROW(parse_paper_scene(base + "[[stage]]\nsteps = 1\nmethod = \"cg\"\n", "t.toml"), SceneError);
  // FIRE parameters only for FIRE stages, in range, known keys
  EXPECT_THROW(parse_paper_scene(base + "[[stage]]\nsteps = 1\n[stage.fire]\ndt_max = 1.0\n", "t.toml"), SceneError);
  EXPECT_THROW(
      parse_paper_scene(base + "[[stage]]\nsteps = 1\nmethod = \"fire\"\n[stage.fire]\ndt_max = 5.0\n", "t.toml"),
      SceneError);
  EXPECT_THROW(parse_paper_scene(base + "[[stage]]\nsteps = 1\nmethod = \"fire\"\n[stage.fire]\nbeta = 1\n", "t.toml"),
               SceneError);
  const Scene ok =
      parse_paper_scene(base +
                            "[time]\nintegrator = \"velocity_verlet\"\n[bonds]\nformulation = \"total\"\n"
                            "[[stage]]\nsteps = 1\nmethod = \"fire\"\n[stage.fire]\ndt_max = 0.9\nn_delay = 3\n",
                        "t.toml");
  EXPECT_EQ(ok.time.integrator, Integrator::VelocityVerlet);
  EXPECT_EQ(ok.bonds.formulation, BondFormulation::Total);
  EXPECT_EQ(ok.stages[0].method, StageMethod::Fire);
  EXPECT_DOUBLE_EQ(ok.stages[0].fire.dt_max, 0.9);
  EXPECT_EQ(ok.stages[0].fire.n_delay, 3);
  // a FIRE stage takes no damping and no prescribed motion
  const std::string grp = "[[group]]\nname = \"g\"\ntube = \"t\"\nelements = [0, 0]\n";
  EXPECT_THROW(parse_paper_scene(straight_tube_toml(5, "\"bonds\", \"local_damping\"") +
                                     "[[stage]]\nsteps = 1\nmethod = \"fire\"\n[stage.damping]\nlocal_alpha = 0.5\n",
                                 "t.toml"),
               SceneError);
  EXPECT_THROW(parse_paper_scene(base + grp +
                                     "[[stage]]\nsteps = 1\nmethod = \"fire\"\n[[stage.action]]\ntype = \"velocity\"\n"
                                     "group = \"g\"\nvalue = [\"1 A/ps\", \"0 A/ps\", \"0 A/ps\"]\n",
                                 "t.toml"),
               SceneError);
}

CNTDEM_BACKEND_TEST_SUITE(Fire);

namespace {

// The two-tube validation scene (vdW adhesion pulls tubes 30 A apart to L0)
// relaxed for `steps` steps with damped dynamics or FIRE; returns the
// residual and the mean spacing error.
template <class E>
double relax_two_tubes(const std::string& formulation, const std::string& stage_lines, long steps,
                       double& spacing_error) {
  const std::string text =
      "[scene]\nname = \"two\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n"
      "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 21\n"
      "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 21\ncenter = [\"0 A\", \"30 A\", \"0 A\"]\n"
      "[bonds]\nformulation = \"" +
      formulation +
      "\"\n[vdw]\nskin = \"5 A\"\n[damping]\nlocal_alpha = 0.7\n"
      "[[stage]]\nsteps = " +
      std::to_string(steps) + "\n" + stage_lines;
  const Scene sc = parse_paper_scene(text, "two.toml");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  run_stages(sim);
  sim.check_health();
  const HostState s = sim.download();
  spacing_error = std::fabs(mean_pair_spacing(s.x, 0, 21, 21, 21) - h.types[0].L0) / h.types[0].L0;
  return sim.thermo().residual();
}

// A clamped 21-element tube under a transverse tip force and a tip moment
// with twisting and bending parts (rotations matter), relaxed for `steps`
// steps; returns the residual.
template <class E>
double relax_loaded_beam(const std::string& formulation, const std::string& stage_lines, long steps) {
  const std::string text =
      "[scene]\nname = \"beam\"\neffects = [\"bonds\", \"local_damping\"]\n"
      "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 21\n"
      "[[group]]\nname = \"clamp\"\ntube = \"t\"\nelements = [0, 0]\n"
      "[[group]]\nname = \"tip\"\ntube = \"t\"\nelements = [-1, -1]\n"
      "[bonds]\nformulation = \"" +
      formulation +
      "\"\n[damping]\nlocal_alpha = 0.7\n"
      "[[stage]]\nsteps = " +
      std::to_string(steps) + "\n" + stage_lines +
      "[[stage.action]]\ntype = \"fix\"\ngroup = \"clamp\"\n"
      "[[stage.action]]\ntype = \"force\"\ngroup = \"tip\"\nvalue = [\"0 eV/A\", \"0.5 eV/A\", \"0.2 eV/A\"]\n"
      "[[stage.action]]\ntype = \"moment\"\ngroup = \"tip\"\nvalue = [\"20 eV\", \"10 eV\", \"0 eV\"]\n";
  const Scene sc = parse_paper_scene(text, "beam.toml");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  run_stages(sim);
  sim.check_health();
  return sim.thermo().residual();
}

}  // namespace

TYPED_TEST(Fire, RelaxesABentTwistedBeamFurtherThanDampedDynamics) {
  for (const char* f : {"incremental", "total"}) {
    const long steps = 4000;
    const double r_damped = relax_loaded_beam<TypeParam>(f, "", steps);
    const double r_fire = relax_loaded_beam<TypeParam>(f, "method = \"fire\"\n", steps);
    std::printf("[ loaded beam, %s bonds, %ld steps ] residual: damped (local 0.7) %.3e, FIRE %.3e eV/A\n", f, steps,
                r_damped, r_fire);
    EXPECT_LT(r_fire, 0.1 * r_damped) << f;
  }
}

TYPED_TEST(Fire, RelaxesTwoTubesFurtherThanDampedDynamicsInTheSameSteps) {
  for (const char* f : {"incremental", "total"}) {
    double err_damped, err_fire;
    const long steps = 3000;
    const double r_damped = relax_two_tubes<TypeParam>(f, "", steps, err_damped);
    const double r_fire = relax_two_tubes<TypeParam>(f, "method = \"fire\"\n", steps, err_fire);
    std::printf(
        "[ two tubes, %s bonds, %ld steps ] residual: damped %.3e, FIRE %.3e eV/A; spacing error: damped "
        "%.2e, FIRE %.2e\n",
        f, steps, r_damped, r_fire, err_damped, err_fire);
    EXPECT_LT(r_fire, 0.1 * r_damped) << f;
    EXPECT_LT(err_fire, 1e-4) << f;
  }
}
