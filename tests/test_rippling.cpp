// Rippling (kernels/bending_law.hpp): past the critical bending angle the
// moment keeps growing with the reduced stiffness, continuously, and is the
// derivative of the bond's energy; a tube bent by end moments follows the
// rippled moment-curvature curve with the law's energy, for both bond
// formulations on every backend, and straightens again when the moments are
// taken off (the law is elastic); a restart in the rippled range continues bit
// for bit; the scene keys need rippling's units and ranges.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "analysis/bending_analysis.hpp"
#include "backend_harness.hpp"
#include "bending_law.hpp"
#include "paper_scene.hpp"
#include "parallel_bond.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

// Linear below theta_c, rippled past it: E / k and M / k.
double energy_per_k(double theta, double tc, double r) {
  return theta > tc ? BendingLaw::rippled_energy_per_stiffness(theta, tc, r) : 0.5 * theta * theta;
}
double moment_per_k(double theta, double tc, double r) { return theta * BendingLaw::moment_factor(theta, tc, r); }

// A free tube of `elements` bent by opposite end moments ramped to `moment`
// (eV) over `steps`, then (stage 2) with the moments off until it is at rest.
std::string bent_tube(const std::string& formulation, int elements, double moment, long steps) {
  const std::string m = std::to_string(moment);
  return "[scene]\nname = \"bend\"\neffects = [\"bonds\", \"rippling\", \"local_damping\"]\n"
         "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = " +
         std::to_string(elements) +
         "\n"
         "[[group]]\nname = \"left\"\ntube = \"t\"\nelements = [0, 0]\n"
         "[[group]]\nname = \"right\"\ntube = \"t\"\nelements = [-1, -1]\n"
         "[bonds]\nformulation = \"" +
         formulation +
         "\"\n"
         "[rippling]\ncritical_curvature = \"0.3 1/nm\"\nstiffness_ratio = 0.5\n"
         "[damping]\nlocal_alpha = 0.7\n"
         "[[stage]]\nsteps = " +
         std::to_string(steps) +
         "\n"
         "[[stage.action]]\ntype = \"moment\"\ngroup = \"left\"\nvalue = [\"0 eV\", \"0 eV\", \"-" +
         m +
         " eV\"]\nramp = \"linear\"\n"
         "[[stage.action]]\ntype = \"moment\"\ngroup = \"right\"\nvalue = [\"0 eV\", \"0 eV\", \"" +
         m +
         " eV\"]\nramp = \"linear\"\n"
         "[[stage]]\nsteps = 40000\nmin_steps = 100\nuntil_max_force = \"1e-6 eV/A\"\n";
}

}  // namespace

TEST(BendingLaw, MomentIsContinuousAndIsTheEnergyDerivative) {
  const double tc = 0.1, r = 0.4, h = 1e-6;
  for (double theta : {0.02, 0.0999, 0.1001, 0.2, 0.7, 2.0}) {
    const double dE = (energy_per_k(theta + h, tc, r) - energy_per_k(theta - h, tc, r)) / (2 * h);
    EXPECT_NEAR(dE, moment_per_k(theta, tc, r), 1e-8) << theta;
  }
  // no jump at theta_c, the slope past it is r, and below it the law is exactly linear
  EXPECT_NEAR(moment_per_k(tc + 1e-9, tc, r), moment_per_k(tc - 1e-9, tc, r), 2e-9);
  EXPECT_NEAR(moment_per_k(0.5, tc, r) - moment_per_k(0.4, tc, r), r * 0.1, 1e-12);
  EXPECT_EQ(BendingLaw::moment_factor(0.09, tc, r), 1.0);
  EXPECT_TRUE(BendingLaw{}.linear());
}

// The incremental bond keeps the linear moment in its memory; what it exerts
// and the energy it reports follow the law of the angle that memory holds.
TEST(BendingLaw, IncrementalBondExertsTheRippledMomentOfItsStoredAngle) {
  const BondStiffness k{10, 5, 3, 200};
  const double tc = 0.05, r = 0.3;
  BondMemory m;
  m.normal = {1, 0, 0};
  m.twist_moment = 0.6;
  m.normal_force = -2;
  const double theta = 0.15;
  m.bend_moment = Vec3<double>{0, 0.6, 0.8} * (k.kn_bend * theta);
  const Vec3<double> M = ParallelBondIncremental::moment_on_j(m, k, tc, r);
  EXPECT_NEAR(M.x, 0.6, 1e-14);  // twist untouched
  EXPECT_NEAR(std::hypot(M.y, M.z), k.kn_bend * moment_per_k(theta, tc, r), 1e-12);
  EXPECT_NEAR(M.z / M.y, 0.8 / 0.6, 1e-12);  // same direction
  const double others = 0.5 * (4.0 / 10 + 0.36 / 3);
  EXPECT_NEAR(ParallelBondIncremental::energy(m, k, tc, r), others + k.kn_bend * energy_per_k(theta, tc, r), 1e-12);
  // below the critical angle: the linear law's own numbers, bit for bit
  m.bend_moment = Vec3<double>{0, 0.6, 0.8} * (k.kn_bend * 0.04);
  EXPECT_EQ(ParallelBondIncremental::moment_on_j(m, k, tc, r).y, ParallelBondIncremental::moment_on_j(m).y);
  EXPECT_EQ(ParallelBondIncremental::energy(m, k, tc, r), ParallelBondIncremental::energy(m, k));
}

TEST(RipplingScene, KeysNeedUnitsRangesAndTheBonds) {
  const std::string base = "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 5\n[[stage]]\nsteps = 1\n";
  auto parse = [&](const std::string& effects, const std::string& section) {
    return parse_paper_scene("[scene]\nname = \"s\"\neffects = [" + effects + "]\n" + base + section, "r.toml");
  };
  const Scene ok = parse("\"bonds\", \"rippling\"", "[rippling]\ncritical_curvature = \"0.02 1/A\"\n");
  EXPECT_DOUBLE_EQ(ok.effect_params.at("rippling").number("critical_curvature"), 0.02);
  EXPECT_DOUBLE_EQ(ok.effect_params.at("rippling").number("stiffness_ratio"), 0.65);  // the default
  auto refused = [&](const std::string& effects, const std::string& section, const std::string& says) {
    try {
      parse(effects, section);
      ADD_FAILURE() << "accepted: " << section;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  refused("\"bonds\", \"rippling\"", "[rippling]\ncritical_curvature = 0.3\n", "critical_curvature");
  refused("\"bonds\", \"rippling\"", "[rippling]\ncritical_curvature = \"0.3 nm\"\n", "1/nm");
  refused("\"bonds\", \"rippling\"", "[rippling]\nstiffness_ratio = 1.5\n", "stiffness_ratio");
  refused("\"bonds\", \"rippling\"", "[rippling]\nstiffness_ratio = 0\n", "stiffness_ratio");
  refused("\"rippling\"", "", "bonds");
}

CNTDEM_BACKEND_TEST_SUITE(Rippling);

// M = 3000 eV on a 9-element tube with kappa_c = 0.3 1/nm (EI kappa_c = 3600
// eV) stays linear; 6000 eV goes past it. The static curvature is the law's to
// what the slow ramp and the residual motion leave (0.3%), the bond energy
// the law's energy over the tube's length to the same; with the moments off
// the tube comes back to straight and stress-free.
TYPED_TEST(Rippling, EndMomentsFollowTheRippledCurveAndTheTubeStraightensAgain) {
  using E = TypeParam;
  for (const std::string formulation : {"incremental", "total"}) {
    for (const double moment : {3000.0, 6000.0}) {
      SCOPED_TRACE(formulation + " " + std::to_string(moment) + " eV");
      const Scene sc = parse_paper_scene(bent_tube(formulation, 9, moment, 20000), "test");
      const HostSystem h = build_system(sc);
      Simulation<E> sim(sc, h);
      sim.begin_stage(sc.stages[0]);
      for (long k = 0; k < sc.stages[0].steps; ++k) sim.step();
      const TubeParams& p = h.types.at(0);
      const double EI = p.youngs * p.bend_inertia, kc = 0.03, r = 0.5;
      const double predicted = moment > EI * kc ? kc + (moment - EI * kc) / (r * EI) : moment / EI;
      const double kappa = chain_curvature(sim.download().x, 0, 9);
      EXPECT_NEAR(kappa / predicted, 1.0, 3e-3);
      const double e_law = law_energy(EI, predicted, kc, r) * 8 * p.spacing;
      const double e_bond = sim.thermo().energy("bond");
      EXPECT_NEAR(e_bond / e_law, 1.0, 6e-3);
      sim.begin_stage(sc.stages[1]);
      for (long k = 0; k < sc.stages[1].steps; ++k) sim.step();
      // the incremental memory carries its moments along with the frame only to
      // first order in each step's rotation, so a load cycle through 0.3 rad
      // per bond leaves ~1e-3 of the curvature (docs/bond_formulations.md)
      EXPECT_LT(chain_curvature(sim.download().x, 0, 9), (formulation == "total" ? 1e-3 : 3e-3) * kappa);
      EXPECT_LT(sim.thermo().energy("bond"), 1e-5 * e_bond);
    }
  }
}

// A checkpoint in the rippled range continues to the same bits (the per-bond
// critical angles come from the rest state, not the restored one).
TYPED_TEST(Rippling, RestartPastTheCriticalCurvatureIsBitwise) {
  using E = TypeParam;
  for (const std::string formulation : {"incremental", "total"}) {
    SCOPED_TRACE(formulation);
    const Scene sc = parse_paper_scene(bent_tube(formulation, 7, 6000, 4000), "test");
    const auto run = cntdem::testing::run_straight_and_split<E>(sc, build_system(sc), 3000, 4000);
    auto& straight = *run.straight;
    auto& resumed = *run.resumed;
    // the checkpoint (3/4 of the ramp) is past kappa_c = 0.03 1/A: the end is past 0.03 / 0.75
    ASSERT_GT(chain_curvature(straight.download().x, 0, 7), 0.04);
    EXPECT_EQ(resumed.download().x, straight.download().x);
    EXPECT_EQ(resumed.download().q, straight.download().q);
    EXPECT_EQ(resumed.thermo().energy("bond"), straight.thermo().energy("bond"));
  }
}
