// The substrate (src/params/substrate_law.hpp, kernels/substrate*.hpp): the
// 9-3 wall is the Lennard-Jones pair integrated over a half-space (checked
// by quadrature); the element law is that wall integrated over the tube's
// outer wall (checked by adaptive quadrature against the tabulated law and
// its closed-form small-gap limit); the force is -dE/dx, normal to the wall,
// continuous at the core switch and the cutoff; a tube settles at the law's
// equilibrium gap with the law's adhesion energy on every backend; a moving
// wall moves with the run's time through a restart; a wall along a periodic
// direction or a tube inside its core is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "backend_harness.hpp"
#include "paper_scene.hpp"
#include "params/quadrature.hpp"
#include "params/substrate_law.hpp"
#include "params/tube_params.hpp"
#include "run/substrate_stage.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

double rel(double a, double b) { return std::fabs(a - b) / std::max(std::fabs(b), 1e-300); }

// The law's exact energy (both parts) at gap g, by nested adaptive quadrature
// over the tube wall: phi around it and x along the element.
double exact_element_energy(const TubeParams& p, double rho_v, double g) {
  QuadOptions o;
  o.rel_tol = 1e-12;
  const double r = p.tube_radius;
  const auto q = integrate_2d(
      [&](double x, double phi) {
        (void)x;  // parallel to the wall: the height does not depend on x
        double ur, ua;
        wall_atom_energy(p, rho_v, g + r * (1 - std::cos(phi)), ur, ua);
        return p.rho_c * r * (ur - ua);
      },
      -0.5 * p.spacing, 0.5 * p.spacing, -M_PI, M_PI, o);
  EXPECT_TRUE(q.converged);
  return q.value;
}

// Two-element tubes along y (no bonds listed: only the wall acts) over a +z
// wall at z = 0, at the given axis heights.
std::string elements_over_wall(const std::vector<double>& heights, const std::string& extra = "") {
  std::string s = "[scene]\nname = \"wall\"\neffects = [\"substrate\"]\n";
  for (std::size_t i = 0; i < heights.size(); ++i)
    s += "[[tube]]\nname = \"e" + std::to_string(i) +
         "\"\npreset = \"paper-mwcnt\"\nelements = 2\ndirection = [0.0, 1.0, 0.0]\ncenter = [\"" +
         std::to_string(60.0 * i) + " A\", \"0 A\", \"" + std::to_string(heights[i]) + " A\"]\n";
  return s + "[substrate]\nheight = \"0 A\"\n" + extra + "[[stage]]\nsteps = 1\n";
}

// E_substrate of the system as built (a fresh simulation: forces are computed once per step).
template <class E>
double substrate_energy(const Scene& sc, const HostSystem& h) {
  Simulation<E> sim(sc, h);
  sim.compute_forces();
  return sim.thermo().energy("substrate");
}

}  // namespace

// U(h) = rho_v int_{half-space} v(d) dV, with the depth z and the radial
// distance s as the two quadrature variables (the angle gives 2 pi s).
TEST(SubstrateLaw, WallAtomEnergyIsTheHalfSpaceIntegralOfTheLennardJonesPair) {
  const TubeParams p = paper_mwcnt();
  const double rho_v = graphite_atom_density(p), s6 = std::pow(p.sigma, 6);
  QuadOptions o;
  o.rel_tol = 1e-11;
  for (double h : {2.9, 3.3, 4.0, 7.0, 15.0}) {
    double rep, att;
    wall_atom_energy(p, rho_v, h, rep, att);
    auto part = [&](int n) {  // int int rho_v 4 eps sigma^n d^-n 2 pi s ds dz
      return integrate(
                 [&](double z) {
                   return integrate(
                              [&](double s) {
                                const double d2 = s * s + (h + z) * (h + z);
                                return 2 * M_PI * s * std::pow(d2, -0.5 * n);
                              },
                              0, INFINITY, o)
                       .value;
                 },
                 0, INFINITY, o)
          .value;
    };
    EXPECT_LT(rel(rep, rho_v * 4 * p.epsilon * s6 * s6 * part(12)), 1e-8) << h;
    EXPECT_LT(rel(att, rho_v * 4 * p.epsilon * s6 * part(6)), 1e-8) << h;
  }
  // graphite from the model's graphene: 0.3818 atoms/A^2 per 3.35 A
  EXPECT_NEAR(graphite_atom_density(p), 0.11396, 1e-5);
}

// The element law (its trapezoid rule in phi) against adaptive quadrature
// over the wall, and the table the kernels use against both, between nodes.
TEST(SubstrateLaw, TabulatedLawIsTheIntegralOverTheTubeWall) {
  const TubeParams p = paper_mwcnt();
  const double rho_v = graphite_atom_density(p), r = p.tube_radius;
  const SubstrateTable t = tabulate_substrate(p, rho_v, 0.25, 40.0 / r);
  double v_min = 0;
  for (double g : {2.6, 3.0, 3.1, 4.4, 8.0, 17.3, 39.0}) {
    double rep, att;
    substrate_element_parts(p, rho_v, g, rep, att);
    const double exact = exact_element_energy(p, rho_v, g);
    EXPECT_LT(std::fabs(rep - att - exact), 1e-11 * (rep + att)) << g;
    double V, dV;
    substrate_table_energy(t, g / r, V, dV);
    EXPECT_LT(std::fabs(V - exact), 2e-8 * (rep + att)) << "table at gap " << g;
    // the table's slope is the integral's: central difference of the exact parts
    const double hd = 1e-5 * g;
    double r1, a1, r2, a2;
    substrate_element_parts(p, rho_v, g + hd, r1, a1);
    substrate_element_parts(p, rho_v, g - hd, r2, a2);
    const double slope = ((r1 - a1) - (r2 - a2)) / (2 * hd);
    EXPECT_LT(std::fabs(dV / r - slope), 1e-6 * std::max(std::fabs(slope), 1e-3)) << "slope at gap " << g;
    v_min = std::min(v_min, exact);
  }
  // near its minimum the law holds a tube with about 2.9 eV per nm (3.02 A gap)
  EXPECT_NEAR(v_min / p.spacing * 10, -2.899, 0.002);
}

// The closed form V ~ P_rep D^-8.5 - P_att D^-2.5 is each part's small-gap limit.
TEST(SubstrateLaw, ClosedFormIsTheSmallGapLimit) {
  const TubeParams p = paper_mwcnt();
  const double rho_v = graphite_atom_density(p), r = p.tube_radius;
  const SubstrateAsymptote a = substrate_asymptote(p, rho_v);
  double prev_rep = 1, prev_att = 1;
  for (double D : {0.3, 0.03, 0.003}) {
    double rep, att;
    substrate_element_parts(p, rho_v, D * r, rep, att, 1 << 16);
    const double er = std::fabs(rep / (a.rep * std::pow(D, -8.5)) - 1),
                 ea = std::fabs(att / (a.att * std::pow(D, -2.5)) - 1);
    EXPECT_LT(er, prev_rep) << D;  // the error falls with D (as O(D))
    EXPECT_LT(ea, prev_att) << D;
    prev_rep = er, prev_att = ea;
  }
  EXPECT_LT(prev_rep, 0.01);
  EXPECT_LT(prev_att, 0.01);
}

CNTDEM_BACKEND_TEST_SUITE(Substrate);

// Elements at heights across the law (core, well, tail, past the cutoff):
// each force is -dE/dz by central differences, and has no x or y part.
TYPED_TEST(Substrate, ForceIsMinusTheEnergyGradientAlongTheNormal) {
  using E = TypeParam;
  const std::vector<double> z0 = {13.0, 13.3, 16.0, 25.0, 49.0, 52.0};
  const Scene sc = parse_paper_scene(elements_over_wall(z0), "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  sim.compute_forces();
  const HostState s0 = sim.download();
  const double hz = 1e-5;
  for (std::size_t t = 0; t < z0.size(); ++t) {
    const std::size_t i = 2 * t;  // the first element of tube t
    auto energy_at = [&](double dz) {
      HostSystem moved = h;
      moved.x[3 * i + 2] += dz;
      return substrate_energy<E>(sc, moved);
    };
    const double fd = -(energy_at(hz) - energy_at(-hz)) / (2 * hz);
    EXPECT_NEAR(s0.force[3 * i + 2], fd, 1e-6 * std::max(1.0, std::fabs(fd))) << "element " << i;
    EXPECT_EQ(s0.force[3 * i], 0.0);
    EXPECT_EQ(s0.force[3 * i + 1], 0.0);
  }
  EXPECT_EQ(s0.force[3 * 10 + 2], 0.0);  // 41.8 A gap: past the cutoff
}

// The law the kernels evaluate: continuous at the core switch (2.54 A) and
// the cutoff (40 A), a constant repulsion inside the core, nothing beyond.
TEST(SubstrateLaw, ContinuousAtTheCoreSwitchAndTheCutoff) {
  const TubeParams p = paper_mwcnt();
  const double r = p.tube_radius;
  const auto law = make_substrate_law<Kokkos::HostSpace>(p, graphite_atom_density(p), 40.0, 0.25);
  for (double gap : {0.25 * r, 40.0}) {
    double v1, g1, v2, g2;
    ASSERT_TRUE(law.at_height(r + gap - 1e-9, v1, g1));
    const bool inside = law.at_height(r + gap + 1e-9, v2, g2);
    if (!inside) v2 = 0, g2 = g1;                              // past the cutoff
    EXPECT_NEAR(v1, v2, 3e-9 * std::fabs(g1) + 1e-12) << gap;  // what the slope adds over 2e-9 A
    EXPECT_NEAR(g1, g2, 1e-6 * std::fabs(g1) + 1e-9) << gap;   // the slope too, at the switch
  }
  double va, ga, vb, gb;
  law.at_height(r + 1.0, va, ga);
  law.at_height(r - 3.0, vb, gb);  // behind the surface: still finite, the same push
  EXPECT_EQ(ga, gb);
  EXPECT_LT(ga, 0.0);
  EXPECT_NEAR(vb - va, -4.0 * ga, 1e-9 * std::fabs(va));
}

// A straight tube released 8 A above the surface settles at the law's
// equilibrium gap; its energy per length is the law's minimum.
TYPED_TEST(Substrate, TubeSettlesWithTheLawsAdhesionEnergy) {
  using E = TypeParam;
  const Scene sc = parse_paper_scene(
      "[scene]\nname = \"adhere\"\neffects = [\"bonds\", \"substrate\", \"local_damping\"]\n"
      "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 11\n"
      "[substrate]\nheight = \"-18.17 A\"\n"
      "[[stage]]\nsteps = 20000\nmin_steps = 500\nuntil_max_force = \"1e-7 eV/A\"\n",
      "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  cntdem::testing::run_stages(sim);
  nlohmann::json rec;
  for (const auto* st : sim.force_stages()) st->record(rec);
  const auto& sub = rec["substrate"];
  EXPECT_EQ(sub["elements_in_range"], 11);
  EXPECT_LT(rel(sub["energy_per_length_in_range_eV_per_nm"].get<double>(),
                sub["law_minimum_energy_per_length_eV_per_nm"].get<double>()),
            1e-9);
  const HostState s = sim.download();
  for (int i = 0; i < 11; ++i)
    EXPECT_NEAR(s.x[3 * i + 2] + 18.17 - h.types[0].tube_radius, sub["law_equilibrium_gap_A"].get<double>(), 1e-4);
}

// The wall moves at its velocity with the run's time, and a restart puts it
// where it was: a run split by a checkpoint gives the same bits.
TYPED_TEST(Substrate, MovingWallRestartsBitwise) {
  using E = TypeParam;
  const Scene sc = parse_paper_scene(
      "[scene]\nname = \"press\"\neffects = [\"bonds\", \"substrate\"]\n"
      "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 5\n"
      "[substrate]\nheight = \"-30 A\"\nvelocity = \"0.5 A/ps\"\n"
      "[[stage]]\nsteps = 3000\n",
      "test");
  const auto run = cntdem::testing::run_straight_and_split<E>(sc, build_system(sc), 2000, 3000);
  auto& straight = *run.straight;
  auto& resumed = *run.resumed;
  EXPECT_EQ(resumed.download().x, straight.download().x);
  EXPECT_EQ(resumed.thermo().energy("substrate"), straight.thermo().energy("substrate"));
  // the wall came up 0.5 A/ps x t and pulled the tube: it is no longer at z = 0
  EXPECT_GT(std::fabs(straight.download().x[2]), 1e-3);
  EXPECT_LT(straight.thermo().energy("substrate"), 0.0);
}

TEST(SubstrateScene, RefusesAPeriodicNormalAndTubesInsideTheCore) {
  const auto refused = cntdem::testing::expect_scene_refused;
  refused(elements_over_wall({11.0}), "substrate.height", "inside the wall's repulsive core");
  refused(elements_over_wall({-20.0}), "substrate.height", "inside the wall's repulsive core");  // below it
  refused(elements_over_wall({20.0}, "normal = \"+q\"\n"), "substrate.normal", "one of");
  refused(elements_over_wall({20.0}, "cutoff = \"4 A\"\n"), "substrate.cutoff", "twice the core switch");
  const std::string periodic =
      "[scene]\nname = \"p\"\neffects = [\"substrate\"]\n[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\n"
      "elements = 3\n[box]\nlo = [\"-50 A\", \"-50 A\", \"-50 A\"]\nhi = [\"50 A\", \"50 A\", \"50 A\"]\n"
      "periodic = [\"x\", \"y\", \"z\"]\n[substrate]\nheight = \"-30 A\"\n[[stage]]\nsteps = 1\n";
  refused(periodic, "substrate.normal", "periodic direction");
}
