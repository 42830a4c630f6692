// Short-run reference test (after LAMMPS' force-style tests): a tiny scene
// with every force effect (bonds, vdW with crossing and parallel tubes,
// damping) from seeded random velocities; energies, forces and torques at
// step 0 and after 200 steps are compared with tests/reference/*.json.
// Regenerate the file after an intended change of the physics with
//   CNTDEM_REGENERATE_REFERENCE=1 build/tests/test_reference
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

const char* kScene =
    "[scene]\nname = \"reference\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n"
    "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 12\n"
    "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"1.3 A\", \"24.5 A\", \"0 A\"]\n"
    "[[tube]]\nname = \"c\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"0.7 A\", \"12 A\", \"23.6 A\"]\n"
    "direction = [0.766, 0.643, 0.0]\n"
    "[damping]\nlocal_alpha = 0.3\n"
    "[[stage]]\nsteps = 200\n";

nlohmann::json snapshot(Simulation<Kokkos::DefaultHostExecutionSpace>* /*unused tag*/, const Thermo& t,
                        const HostState& s) {
  return {{"step", t.step}, {"bond_energy", t.energy("bond")}, {"vdw_energy", t.energy("vdw")},
          {"kinetic_energy", t.kinetic()}, {"force", s.force}, {"torque", s.torque}};
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::fabs(x));
  return m;
}

void compare(const nlohmann::json& ref, const nlohmann::json& got, double rel) {
  const long step = ref["step"];
  for (const char* e : {"bond_energy", "vdw_energy", "kinetic_energy"}) {
    const double r = ref[e], g = got[e];
    EXPECT_NEAR(g, r, rel * std::max(1.0, std::fabs(r))) << e << " at step " << step;
  }
  for (const char* v : {"force", "torque"}) {
    const std::vector<double> r = ref[v], g = got[v];
    ASSERT_EQ(r.size(), g.size());
    const double scale = max_abs(r);
    for (std::size_t k = 0; k < r.size(); ++k)
      ASSERT_NEAR(g[k], r[k], rel * scale) << v << "[" << k << "] at step " << step;
  }
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(ShortRunReference);

TYPED_TEST(ShortRunReference, MatchesStoredEnergiesForcesTorques) {
  const Scene sc = parse_paper_scene(kScene, "reference");
  HostSystem h = build_system(sc);
  std::mt19937 rng(2024);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 3.0 * nd(rng);       // A/ps
  for (auto& w : h.omega) w = 0.03 * nd(rng);  // rad/ps
  Simulation<TypeParam> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  nlohmann::json got = nlohmann::json::array();
  sim.compute_forces();
  got.push_back(snapshot(nullptr, sim.thermo(), sim.download()));
  for (int k = 0; k < 200; ++k) sim.step();
  sim.compute_forces();
  got.push_back(snapshot(nullptr, sim.thermo(), sim.download()));
  ASSERT_LT(got[0]["vdw_energy"].get<double>(), -1.0);  // the scene really exercises vdW

  const std::string path = std::string(CNTDEM_SOURCE_DIR) + "/tests/reference/short_run.json";
  if (std::getenv("CNTDEM_REGENERATE_REFERENCE")) {
    std::ofstream(path) << got.dump(1) << "\n";
    GTEST_SKIP() << "regenerated " << path;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in.good()) << "missing " << path << " (regenerate with CNTDEM_REGENERATE_REFERENCE=1)";
  const auto ref = nlohmann::json::parse(in);
  // Step 0 is a pure force evaluation: round-off only. After 200 damped steps
  // from random velocities, different compilers (FMA contraction) and
  // backends may differ by amplified round-off; 1e-8 of the force scale
  // still catches any change of a force law.
  compare(ref[0], got[0], 1e-12);
  compare(ref[1], got[1], 1e-8);
}

#if defined(KOKKOS_ENABLE_SERIAL) && defined(KOKKOS_ENABLE_OPENMP)
// Force sums are gathered per element in a fixed order (no atomics), so the
// threaded backend reproduces the serial one bit for bit, step after step.
TEST(BackendParity, OpenMPEqualsSerialBitwiseAfter200Steps) {
  const Scene sc = parse_paper_scene(kScene, "reference");
  HostSystem h = build_system(sc);
  std::mt19937 rng(7);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 3.0 * nd(rng);
  for (auto& w : h.omega) w = 0.03 * nd(rng);
  auto run = [&](auto tag) {
    using E = decltype(tag);
    Simulation<E> sim(sc, h);
    sim.begin_stage(sc.stages[0]);
    for (int k = 0; k < 200; ++k) sim.step();
    sim.compute_forces();
    return sim.download();
  };
  const HostState a = run(Kokkos::Serial{}), b = run(Kokkos::OpenMP{});
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.q, b.q);
  EXPECT_EQ(a.force, b.force);
  EXPECT_EQ(a.torque, b.torque);
}
#endif
