// A tube closed through a periodic box ([[tube]] periodic = true): its last element bonds to its
// first across the edge. Strained along its axis with the box, every bond stretches alike, so
// sigma_xx times the box's cross-section is E A eps (both bond formulations, tension and
// compression); its own seam is excluded from vdW like any bonded neighbours; two such tubes side
// by side at L0 have the nearest rule's N V0 and the same energy wherever the seams lie; a box
// edge the tube does not fill, or a slanted tube, is refused naming the key.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "backend_harness.hpp"
#include "paper_scene.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.15g", v);
  return b;
}

const TubeParams& mwcnt() {
  static const TubeParams p = tube_preset("paper-mwcnt");
  return p;
}

// n-element tubes along x closed through a box of n T along x (periodic in x, y, z);
// extra tubes at the given y offsets, each shifted along x by the given number of spacings.
std::string closed_tubes(int n, const std::string& effects, const std::vector<std::pair<double, int>>& tubes,
                         const std::string& extra) {
  const double T = mwcnt().spacing, Lx = n * T;
  std::string s = "[scene]\nname = \"closed\"\neffects = [" + effects + "]\n[model]\npreset = \"paper\"\n";
  for (std::size_t k = 0; k < tubes.size(); ++k)
    s += "[[tube]]\nname = \"t" + std::to_string(k) + "\"\npreset = \"paper-mwcnt\"\nelements = " + std::to_string(n) +
         "\nperiodic = true\ncenter = [\"" + num(tubes[k].second * T) + " A\", \"" + num(tubes[k].first) +
         " A\", \"0 A\"]\n";
  s += "[box]\nlo = [\"" + num(-0.5 * Lx) + " A\", \"-60 A\", \"-60 A\"]\nhi = [\"" + num(0.5 * Lx) +
       " A\", \"60 A\", \"60 A\"]\nperiodic = [\"x\", \"y\", \"z\"]\n" + extra;
  return s;
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(PeriodicTube);

// Affine strain of the box with the tube: the bonds all stretch by eps T, no element feels a net
// force, and sigma_xx (100 A x 100 A... here 120 A x 120 A) equals the bond force E A eps, to
// rounding (1e-9 relative: the incremental bonds sum 400 equal increments).
TYPED_TEST(PeriodicTube, StrainedAlongItsAxisCarriesEAEps) {
  using E = TypeParam;
  for (const std::string formulation : {"incremental", "total"})
    for (const double eps : {2e-3, -1e-3}) {
      SCOPED_TRACE(formulation + " " + std::to_string(eps));
      const Scene sc = parse_paper_scene(
          closed_tubes(24, "\"bonds\"", {{0.0, 0}},
                       "[bonds]\nformulation = \"" + formulation +
                           "\"\n[[stage]]\nsteps = 400\n[[stage.action]]\ntype = \"deform_box\"\naxis = \"x\"\n"
                           "strain = " +
                           num(eps) + "\n"),
          "test");
      const HostSystem h = build_system(sc);
      ASSERT_EQ(h.bonds.size(), 24u);  // the one across the edge too
      Simulation<E> sim(sc, h);
      cntdem::testing::run_stages(sim);
      const Tensor3 sigma = sim.stress();
      const double EA = mwcnt().youngs * mwcnt().area;
      EXPECT_NEAR(sigma.v[0] * 120.0 * 120.0 / (EA * eps), 1.0, 1e-9);
      EXPECT_NEAR(sigma.v[4] * 120.0 * 120.0, 0.0, 1e-9 * std::fabs(EA * eps));
      const HostState s = sim.download();
      for (int i = 0; i < h.n; ++i) EXPECT_NEAR(s.v[3 * i], 0.0, 1e-9) << i;
    }
}

// Its own seam is excluded: a straight closed tube has no vdW energy (elements 0 and n-1 are
// one bond apart, not 23), under both pair rules.
TYPED_TEST(PeriodicTube, SeamIsExcludedFromVdw) {
  using E = TypeParam;
  for (const std::string rule : {"nearest", "multi"}) {
    SCOPED_TRACE(rule);
    const Scene sc =
        parse_paper_scene(closed_tubes(30, "\"bonds\", \"vdw\"", {{0.0, 0}},
                                       "[vdw]\nrule = \"" + rule + "\"\nskin = \"2 A\"\n[[stage]]\nsteps = 1\n"),
                          "test");
    Simulation<E> sim(sc, build_system(sc));
    sim.compute_forces();
    EXPECT_EQ(sim.thermo().energy("vdw"), 0.0);
  }
}

// Two closed tubes at the Eq. (1) equilibrium distance L0: the nearest rule gives every element
// one pair energy (E = n V0, no double count where a run crosses a seam), and both rules give the
// same energy when one tube's elements are renumbered round its loop (its seam moved by 7).
TYPED_TEST(PeriodicTube, SideBySideEnergyDoesNotSeeTheSeams) {
  using E = TypeParam;
  const int n = 40;
  for (const std::string rule : {"nearest", "multi"}) {
    SCOPED_TRACE(rule);
    double energy[2];
    for (int shift = 0; shift < 2; ++shift) {
      const Scene sc =
          parse_paper_scene(closed_tubes(n, "\"bonds\", \"vdw\"", {{0.0, 0}, {mwcnt().L0, 7 * shift}},
                                         "[vdw]\nrule = \"" + rule + "\"\nskin = \"2 A\"\n[[stage]]\nsteps = 1\n"),
                            "test");
      Simulation<E> sim(sc, build_system(sc));
      sim.compute_forces();
      energy[shift] = sim.thermo().energy("vdw");
    }
    EXPECT_LT(energy[0], 0.0);
    EXPECT_NEAR(energy[1], energy[0], 1e-9 * std::fabs(energy[0]));
    if (rule == "nearest") EXPECT_NEAR(energy[0], n * mwcnt().V0, 1e-9 * std::fabs(n * mwcnt().V0));
  }
}

TEST(PeriodicTubeScene, RefusesWhatCannotClose) {
  const auto refused = cntdem::testing::expect_scene_refused;
  const std::string stage = "[[stage]]\nsteps = 1\n";
  std::string t = closed_tubes(10, "\"bonds\"", {{0.0, 0}}, stage);
  // the edge is not 10 T
  std::string longer = t;
  longer.replace(longer.find("hi = [\"") + 7, longer.find(" A", longer.find("hi = [\"")) - longer.find("hi = [\"") - 7,
                 num(0.5 * 10 * mwcnt().spacing + 1.0));
  refused(longer, "tube[0].elements", "must fill its edge");
  // slanted
  std::string slanted = t;
  slanted.replace(slanted.find("periodic = true"), 15, "periodic = true\ndirection = [1.0, 0.1, 0.0]");
  refused(slanted, "tube[0].periodic", "along x, y or z");
  // not periodic along x
  std::string open = t;
  open.replace(open.find("periodic = [\"x\", "), 17, "periodic = [");
  refused(open, "tube[0].periodic", "periodic along x");
  refused(closed_tubes(2, "\"bonds\"", {{0.0, 0}}, stage), "tube[0].elements", "at least 3");
}
