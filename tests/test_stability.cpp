// Stability hard cases 1-5 of the robustness issue, short versions (the long
// ones: perf/stability/case0*.sh, results in perf/results/stability_*.md;
// the measurements themselves are in stability_cases.hpp):
//  1. conservation of linear and angular momentum without damping; force and
//     torque (with r x F) sums vanish;
//  2. energy of an undamped bending tube: bounded, second order in dt;
//  3. objectivity: a prestressed chain turned rigidly through 360 degrees;
//  4. large deformation: a bond bent and twisted beyond 90 degrees, and a
//     tube bent into a full circle, straighten when released;
//  5. time step: the measured instability threshold against the predicted
//     critical step, and a run above it stopped by the stability guard.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "run/runner.hpp"
#include "stability_cases.hpp"

using namespace cntdem;
using namespace cntdem::testing;

// --- 1. Conservation ---------------------------------------------------------------

CNTDEM_BACKEND_TEST_SUITE(Conservation);

TYPED_TEST(Conservation, MomentaConstantWithoutDamping) {
  for (const char* f : {"incremental", "total"})
    for (const char* integ : {"leapfrog", "velocity_verlet"}) {
      const long steps = backend_share<TypeParam>(10000);
      const MomentumDrift d = momentum_drift<TypeParam>(f, integ, 20, steps, 1000);
      std::printf("[ %s / %s, %ld steps ] relative drift: momentum %.2e, angular momentum %.2e\n", f, integ, steps,
                  d.momentum, d.angular_momentum);
      // round-off only: a random walk of ~1e-16 per step
      EXPECT_LT(d.momentum, 1e-10) << f << " " << integ;
      EXPECT_LT(d.angular_momentum, 1e-10) << f << " " << integ;
    }
}

TYPED_TEST(Conservation, ForceAndTorqueSumsVanish) {
  for (const char* f : {"incremental", "total"}) {
    const LoadSums s = load_sums<TypeParam>(f, 300);
    EXPECT_LT(s.vdw_energy, -1.0) << "the scene exercises vdW";
    EXPECT_LT(s.force, 1e-12) << f;
    EXPECT_LT(s.torque, 1e-12) << f;
  }
}

// --- 2. Energy ------------------------------------------------------------------------

CNTDEM_BACKEND_TEST_SUITE(EnergyConservation);

TYPED_TEST(EnergyConservation, TotalFormulationSecondOrderNoDrift) {
  // 5000 steps at 9 fs (half the critical step) against 10000 at 4.5 fs:
  // the same 45 ps, about 25 bending periods (a fifth off Serial); energy
  // sampled every 45 fs, the same instants in both
  const double ps = 9.0 * backend_share<TypeParam>(5);
  for (const char* integ : {"velocity_verlet", "leapfrog"}) {
    const EnergyRun a = bending_energy<TypeParam>("total", integ, 9.0, ps, 5);
    const EnergyRun b = bending_energy<TypeParam>("total", integ, 4.5, ps, 10);
    const double ratio = a.fluctuation / b.fluctuation;
    std::printf(
        "[ total / %s ] E = %.4f eV; fluctuation %.3e eV (9 fs), %.3e eV (4.5 fs): ratio %.3f; drift over "
        "%.0f ps %.1e eV (%.1e of the fluctuation)\n",
        integ, a.mean, a.fluctuation, b.fluctuation, ratio, ps, a.drift, a.drift / a.fluctuation);
    EXPECT_GT(a.mean, 100.0);  // a real deformation: the tube bends by ~30 degrees
    EXPECT_NEAR(ratio, 4.0, 0.5) << integ;
    EXPECT_LT(a.fluctuation, 1e-3 * a.mean) << integ;
    // no secular drift: the fitted trend is well inside the bounded fluctuation
    EXPECT_LT(std::fabs(a.drift), 0.1 * a.fluctuation) << integ;
    EXPECT_LT(std::fabs(b.drift), 0.1 * b.fluctuation) << integ;
  }
}

TYPED_TEST(EnergyConservation, IncrementalFormulationMeasured) {
  // the incremental law has no energy function: its spring energy is what the
  // stored forces hold. Measured and reported: the energy drifts, in
  // proportion to dt (the stored vectors are carried with the frame and
  // incremented with the end-of-step geometry, a first-order scheme).
  const double ps = 9.0 * backend_share<TypeParam>(5);
  const EnergyRun a = bending_energy<TypeParam>("incremental", "velocity_verlet", 9.0, ps, 5);
  const EnergyRun b = bending_energy<TypeParam>("incremental", "velocity_verlet", 4.5, ps, 10);
  std::printf(
      "[ incremental / velocity_verlet ] E = %.4f eV; fluctuation %.3e eV (9 fs), %.3e eV (4.5 fs): ratio "
      "%.3f; drift over %.0f ps %.2e eV (9 fs), %.2e eV (4.5 fs)\n",
      a.mean, a.fluctuation, b.fluctuation, a.fluctuation / b.fluctuation, ps, a.drift, b.drift);
  EXPECT_GT(std::fabs(a.drift), 0.5 * a.fluctuation);  // secular, not a bounded fluctuation
  EXPECT_NEAR(a.drift / b.drift, 2.0, 0.4);            // first order in dt
  EXPECT_LT(std::fabs(a.drift), 0.1 * a.mean);
}

// --- 3. Objectivity ----------------------------------------------------------------------

CNTDEM_BACKEND_TEST_SUITE(Objectivity);

TYPED_TEST(Objectivity, TotalFormulationKeepsLoadMagnitudesUnderRigidRotation) {
  for (int steps : {63, 630}) {  // 0.0997 and 0.00997 rad per step
    const ObjectivityResult r = turn_chain<TypeParam, BondForcesTotal<TypeParam>>(steps);
    std::printf("[ total, 360 deg in %d steps ] largest relative change: force %.2e, moment %.2e\n", steps, r.force,
                r.moment);
    EXPECT_LT(r.force, 1e-12);
    EXPECT_LT(r.moment, 1e-12);
  }
}

TYPED_TEST(Objectivity, IncrementalFormulationErrorMeasured) {
  // the PFC update is objective only to first order in the rotation per step:
  // the chord velocities of a rigid turn give a spurious O(angle^2) contact
  // displacement per step, so the force error over a full turn shrinks in
  // proportion to the step angle. The moments see no relative spin and are
  // carried by exact rotations: their magnitudes stay to round-off.
  const ObjectivityResult coarse = turn_chain<TypeParam, BondForces<TypeParam>>(63);
  const ObjectivityResult fine = turn_chain<TypeParam, BondForces<TypeParam>>(630);
  std::printf(
      "[ incremental, 360 deg ] largest relative change: 0.0997 rad/step force %.3e moment %.3e; 0.00997 "
      "rad/step force %.3e moment %.3e\n",
      coarse.force, coarse.moment, fine.force, fine.moment);
  EXPECT_GT(coarse.force, 1e-3);  // the error is real, and reported, not hidden
  EXPECT_NEAR(coarse.force / fine.force, 10.0, 1.5);
  EXPECT_LT(coarse.moment, 1e-11);
  EXPECT_LT(fine.moment, 1e-11);
}

// --- 4. Large deformation --------------------------------------------------------------------

CNTDEM_BACKEND_TEST_SUITE(LargeDeformation);

TYPED_TEST(LargeDeformation, BondBentAndTwistedBeyond90DegreesStraightens) {
  // 100 degrees of bend and 100 of twist: a 141-degree relative rotation
  const double a = 100.0 * M_PI / 180.0;
  for (const char* f : {"total", "incremental"}) {
    const StraighteningRun r = bend_twist_bond<TypeParam>(f, a);
    std::printf(
        "[ %s ] bond turned %.1f deg (energy %.3e eV), released: relative rotation %.3e deg after %ld steps, "
        "bond energy %.2e eV\n",
        f, r.bent_angle * 180 / M_PI, r.bent_energy, r.final_angle * 180 / M_PI, r.release_steps, r.final_energy);
    EXPECT_NEAR(r.bent_angle, std::sqrt(2.0) * a, 0.01) << f;
    EXPECT_TRUE(r.finite) << f;
    EXPECT_LT(r.quaternion_error, 1e-12) << f;
    EXPECT_LT(r.final_energy, 1e-8 * r.bent_energy) << f;
    // the total formulation returns to its reference; the incremental one
    // relaxes its moments but keeps a path-dependent relative rotation
    if (std::string(f) == "total") EXPECT_LT(r.final_angle, 1e-6) << f;
  }
}

TYPED_TEST(LargeDeformation, TubeBentIntoAFullCircleStraightens) {
  for (const char* f : {"total", "incremental"}) {
    const StraighteningRun r = release_circle<TypeParam>(f, 40, 2000, 6000, 1.5);
    std::printf(
        "[ %s ] full circle: turning angle %.3f rad, bond energy %.1f eV; released: turning angle %.3e rad, "
        "bond energy %.2e eV\n",
        f, r.bent_angle, r.bent_energy, r.final_angle, r.final_energy);
    EXPECT_NEAR(r.bent_angle, 2 * M_PI * 39.0 / 40.0, 0.1) << f;  // the chord between end centres turns 39/40 of 2 pi
    EXPECT_TRUE(r.finite) << f;
    EXPECT_LT(r.quaternion_error, 1e-12) << f;
    EXPECT_LT(std::fabs(r.final_angle), 0.05) << f;  // straight again
    EXPECT_LT(r.final_energy, 1e-3 * r.bent_energy) << f;
  }
}

// --- 5. Time step ---------------------------------------------------------------------------

CNTDEM_BACKEND_TEST_SUITE(TimeStep);

TYPED_TEST(TimeStep, MeasuredThresholdNearPredictedCriticalStep) {
  const double f = instability_threshold<TypeParam>("leapfrog", 7, 1500);  // bisected to 1%
  std::printf("[ leapfrog ] measured instability threshold: dt = %.3f dt_c (predicted 1)\n", f);
  EXPECT_NEAR(f, 1.0, 0.2);
  // velocity Verlet moves the positions exactly as leapfrog: the same limit
  EXPECT_TRUE(stable_at<TypeParam>(0.95 * f, "velocity_verlet", 1500));
  EXPECT_FALSE(stable_at<TypeParam>(1.05 * f, "velocity_verlet", 1500));
}

TYPED_TEST(TimeStep, RunAboveCriticalIsStoppedByTheGuardBeforeNaN) {
  for (const char* f : {"incremental", "total"}) {
    const GuardStop g = run_above_critical<TypeParam>(f, 1.5, 100000);
    std::printf("[ %s ] 1.5 dt_c: %s\n", f, g.message.c_str());
    ASSERT_GT(g.step, 0) << f << ": not stopped";
    EXPECT_NE(g.message.find("unstable integration"), std::string::npos) << g.message;
    EXPECT_NE(g.message.find("1.5 x the critical step"), std::string::npos) << g.message;
    EXPECT_TRUE(g.finite_at_stop) << f << ": the guard fired only after the state went non-finite";
  }
}

TEST(TimeStepRun, GuardStopsTheRunWithARecord) {
  const std::string text =
      "[scene]\nname = \"too-big-dt\"\neffects = [\"bonds\"]\n"
      "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 20\n"
      "[[group]]\nname = \"tip\"\ntube = \"t\"\nelements = [-1, -1]\n"
      "[time]\ndt = \"27 fs\"\nallow_above_critical = true\n"  // 1.5 x the 18 fs limit
      "[[stage]]\nsteps = 100000\n"
      "  [[stage.action]]\n  type = \"force\"\n  group = \"tip\"\n  value = [\"1 eV/A\", \"0.5 eV/A\", \"0 eV/A\"]\n"
      "[output]\nframe_every = 20\nthermo_every = 20\nlammps_dump = false\nh5md = false\n";
  const Scene sc = parse_paper_scene(text, "too_big_dt.toml");
  RunOptions opts;
  opts.out_dir = (std::filesystem::temp_directory_path() / "cntdem_guard_run").string();
  opts.backend = "serial";
  opts.quiet = true;
  opts.plots = false;
  std::filesystem::remove_all(opts.out_dir);
  EXPECT_THROW(run_scene(sc, opts), InstabilityError);
  std::ifstream rf(opts.out_dir + "/run.json");
  ASSERT_TRUE(rf.good());
  const auto rec = nlohmann::json::parse(rf);
  const std::string status = rec["status"];
  EXPECT_EQ(status.rfind("failed: unstable integration at step", 0), 0u) << status;
  EXPECT_TRUE(rec.contains("failed_element"));
}
