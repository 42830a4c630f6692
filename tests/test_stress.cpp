// The virial stress (kernels/virial.hpp): each effect's virial is -dE/d(eps),
// the derivative of its energy under a homogeneous strain of the positions
// (and of the periodic box), checked by central differences for vdW pairs
// under both rules across a periodic boundary and for a bent, stretched and
// twisted bond of the total formulation; a clamped tube pulled by a tip force
// F carries sigma_xx = F L / V, i.e. F over the box's cross-section when the
// box is as long as the tube; without a box the stress is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "backend_harness.hpp"
#include "bond_forces_total.hpp"
#include "bond_virial.hpp"
#include "paper_scene.hpp"
#include "params/constants.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

// Two crossing tubes, x and y periodic, their contact straddling the x edge.
std::string crossing_tubes(const std::string& rule, double box_x, double box_y, double stress_on = true) {
  return "[scene]\nname = \"cross\"\neffects = [\"vdw\"]\n[model]\npreset = \"paper\"\n"
         "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 40\ncenter = [\"0 A\", \"0 A\", \"0 A\"]\n"
         "direction = [1.0, 0.0, 0.0]\n"
         "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 30\ncenter = [\"-95 A\", \"0 A\", \"24.5 A\"]\n"
         "direction = [0.5, 0.8660254, 0.0]\n"
         "[box]\nlo = [\"-100 A\", \"-100 A\", \"-60 A\"]\nhi = [\"" +
         std::to_string(box_x - 100) + " A\", \"" + std::to_string(box_y - 100) +
         " A\", \"60 A\"]\nperiodic = [\"x\", \"y\"]\n"
         "[vdw]\nrule = \"" +
         rule + "\"\nskin = \"2 A\"\n[output]\nstress = " + (stress_on ? "true" : "false") + "\n[[stage]]\nsteps = 1\n";
}

template <class E>
double vdw_energy_of(const std::string& text, double scale_x, double scale_y) {
  const Scene sc = parse_paper_scene(text, "test");
  HostSystem h = build_system(sc);
  for (int i = 0; i < h.n; ++i) {  // affine about the box's lower corner
    h.x[3 * i] = -100 + (h.x[3 * i] + 100) * scale_x;
    h.x[3 * i + 1] = -100 + (h.x[3 * i + 1] + 100) * scale_y;
  }
  Simulation<E> sim(sc, h);
  sim.compute_forces();
  return sim.thermo().energy("vdw");
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(Stress);

// sigma_aa V = -W_aa = dE/d(eps_aa) for the x and y strains of the box with its contents.
TYPED_TEST(Stress, VdwVirialIsTheStrainDerivativeOfTheEnergy) {
  using E = TypeParam;
  for (const std::string rule : {"nearest", "multi"}) {
    SCOPED_TRACE(rule);
    const double Lx = 400, Ly = 420;
    const Scene sc = parse_paper_scene(crossing_tubes(rule, Lx, Ly), "test");
    const HostSystem h = build_system(sc);
    Simulation<E> sim(sc, h);
    sim.compute_forces();
    const double e0 = sim.thermo().energy("vdw");
    ASSERT_LT(e0, -1.0) << "the tubes are not in contact";
    const Tensor3 sigma = sim.stress();
    const double V = Lx * Ly * 120, h_eps = 1e-6;
    for (int a = 0; a < 2; ++a) {
      const double sp = 1 + h_eps, sm = 1 - h_eps;
      const double ep = vdw_energy_of<E>(crossing_tubes(rule, a == 0 ? Lx * sp : Lx, a == 1 ? Ly * sp : Ly),
                                         a == 0 ? sp : 1, a == 1 ? sp : 1);
      const double em = vdw_energy_of<E>(crossing_tubes(rule, a == 0 ? Lx * sm : Lx, a == 1 ? Ly * sm : Ly),
                                         a == 0 ? sm : 1, a == 1 ? sm : 1);
      const double dEde = (ep - em) / (2 * h_eps);
      EXPECT_NEAR(sigma.v[4 * a] * V, dEde, 1e-5 * std::fabs(e0)) << "component " << a << a;
    }
    // symmetric, and the open direction's part is there too (the tubes press in z)
    EXPECT_EQ(sigma.v[1], sigma.v[3]);
  }
}

// A bond bent, stretched, sheared and twisted (total formulation): its virial
// f_j (x) d is -dE/d(eps) for every component of a general (non-symmetric) strain.
TYPED_TEST(Stress, BondVirialIsTheStrainDerivativeOfItsEnergy) {
  using E = TypeParam;
  const Scene sc = parse_paper_scene(
      cntdem::testing::straight_tube_toml(3, "\"bonds\"", "[bonds]\nformulation = \"total\"\n[[stage]]\nsteps = 1\n"),
      "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  const auto& s = sim.state();
  BondForcesTotal<E> bonds(s);  // formed at the straight state
  std::vector<double> bent = h.x;
  bent[3 * 1 + 1] += 0.4, bent[3 * 2 + 0] += 0.3, bent[3 * 2 + 1] += 1.1, bent[3 * 2 + 2] -= 0.5;
  auto set = [&](const std::vector<double>& x) {
    auto m = Kokkos::create_mirror_view(s.x);
    for (int i = 0; i < h.n; ++i)
      for (int c = 0; c < 3; ++c) m(i, c) = x[3 * i + c];
    Kokkos::deep_copy(s.x, m);
  };
  auto energy_strained = [&](int a, int b, double e) {
    std::vector<double> x = bent;
    for (int i = 0; i < h.n; ++i) x[3 * i + a] += e * bent[3 * i + b];  // x -> (1 + e E_ab) x
    set(x);
    bonds.compute(s);
    return bonds.energy();
  };
  set(bent);
  bonds.compute(s);
  const Tensor3 w = bond_virial(s, bonds.force_on_j());
  const double e0 = bonds.energy();
  ASSERT_GT(e0, 1.0);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      const double he = 1e-7;
      const double dEde = (energy_strained(a, b, he) - energy_strained(a, b, -he)) / (2 * he);
      EXPECT_NEAR(w.v[3 * a + b], -dEde, 1e-5 * e0) << "component " << a << b;
    }
}

// A clamped tube under an axial tip force F at rest: every bond carries F, so
// sigma_xx = F L / V, and sigma_xx times the box's cross-section is F when the
// box spans the tube's length L.
TYPED_TEST(Stress, PulledTubeCarriesItsForceOverTheBoxCrossSection) {
  using E = TypeParam;
  const Scene sc = parse_paper_scene(
      "[scene]\nname = \"pull\"\neffects = [\"bonds\", \"local_damping\"]\n"
      "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 11\n"
      "[[group]]\nname = \"clamp\"\ntube = \"t\"\nelements = [0, 0]\n"
      "[[group]]\nname = \"tip\"\ntube = \"t\"\nelements = [-1, -1]\n"
      "[box]\nlo = [\"-25.3 A\", \"-50 A\", \"-50 A\"]\nhi = [\"25.3 A\", \"50 A\", \"50 A\"]\n"
      "[output]\nstress = true\n"
      "[[stage]]\nsteps = 100000\nmin_steps = 1000\nuntil_max_force = \"1e-8 eV/A\"\n"
      "[[stage.action]]\ntype = \"fix\"\ngroup = \"clamp\"\n"
      "[[stage.action]]\ntype = \"force\"\ngroup = \"tip\"\nvalue = [\"5 eV/A\", \"0 eV/A\", \"0 eV/A\"]\n",
      "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  cntdem::testing::run_stages(sim);
  const HostState s = sim.download();
  const double L = s.x[3 * 10] - s.x[0];  // the stretched length
  const Tensor3 sigma = sim.stress();
  EXPECT_NEAR(sigma.v[0] * sim.box_volume() / L, 5.0, 1e-6);
  EXPECT_NEAR(sigma.v[0] * (100.0 * 100.0), 5.0 * L / 50.6, 1e-6);
  EXPECT_NEAR(sigma.v[4], 0.0, 1e-9);
  const Thermo t = sim.thermo();
  ASSERT_EQ(t.extras.size(), 6u);
  EXPECT_EQ(t.extras[0].name, "stress_xx");
  EXPECT_NEAR(t.extras[0].value, sigma.v[0] * constants::GPa_per_eV_A3, 1e-12);
}

TEST(StressScene, NeedsABox) {
  try {
    parse_paper_scene(
        cntdem::testing::straight_tube_toml(3, "\"bonds\"", "[output]\nstress = true\n[[stage]]\nsteps = 1\n"),
        "s.toml");
    ADD_FAILURE() << "accepted";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("'output.stress'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("[box]"), std::string::npos) << e.what();
  }
}
