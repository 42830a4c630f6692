// Periodic boundaries (stability case 8): a bond and a vdW pair across a
// periodic edge give the same forces and torques as the unwrapped copy of
// the same system in an open box, to 1e-13 of the largest; a run with
// folding at every neighbour rebuild tracks the unwrapped run; generated
// periodic systems run; a box too small for one image per pair is refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

constexpr double kL = 150.0;  // periodic edge, A (> 2 (cutoff + skin) = 111.6 A)

// Two short tubes, both crossing x = kL, 23.8-26 A apart (vdW well), at
// generic angles; `box` adds a box periodic in x, y, z with the edge at kL.
std::string crossing_tubes(bool box, const std::string& skin = "5 A") {
  std::string t =
      "[scene]\nname = \"cross\"\neffects = [\"bonds\", \"vdw\"]\n"
      "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 5\n"
      "center = [\"148.3 A\", \"1.1 A\", \"0.2 A\"]\ndirection = [1.0, 0.21, 0.07]\n"
      "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 5\n"
      "center = [\"151.7 A\", \"28.0 A\", \"1.3 A\"]\ndirection = [1.0, -0.13, 0.11]\n"
      "[vdw]\nskin = \"" +
      skin + "\"\n[[stage]]\nsteps = 10\n";
  if (box)
    t += "[box]\nlo = [\"0 A\", \"-75 A\", \"-75 A\"]\nhi = [\"150 A\", \"75 A\", \"75 A\"]\nperiodic = [\"x\", \"y\", "
         "\"z\"]\n";
  return t;
}

// The same random velocities and spins for both copies.
void set_motion(HostSystem& h, unsigned seed, double speed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  for (double& v : h.v) v = speed * u(rng);              // A/ps
  for (double& w : h.omega) w = 0.025 * speed * u(rng);  // rad/ps
}

// Folds x into [0, kL) by subtracting kL: the wrapped copy.
void fold_x(HostSystem& h) {
  for (int i = 0; i < h.n; ++i)
    if (h.x[3 * i] >= kL) h.x[3 * i] -= kL;
}

double max_abs(const std::vector<double>& a) {
  double m = 0;
  for (double v : a) m = std::max(m, std::fabs(v));
  return m;
}

double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t k = 0; k < a.size(); ++k) m = std::max(m, std::fabs(a[k] - b[k]));
  return m;
}

double image(double d, double L) { return d - L * std::floor(d / L + 0.5); }

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(Periodic);

TYPED_TEST(Periodic, BondAndVdwPairAcrossTheBoundaryMatchTheUnwrappedCopy) {
  const Scene open = parse_paper_scene(crossing_tubes(false), "open");
  const Scene periodic = parse_paper_scene(crossing_tubes(true), "periodic");
  HostSystem ha = build_system(open), hb = build_system(periodic);
  set_motion(ha, 5, 2.0);
  set_motion(hb, 5, 2.0);
  fold_x(hb);
  int folded = 0;
  for (int i = 0; i < hb.n; ++i) folded += hb.x[3 * i] != ha.x[3 * i];
  ASSERT_GE(folded, 4) << "both tubes must straddle the edge";
  Simulation<TypeParam> a(open, ha), b(periodic, hb);
  ASSERT_EQ(a.dt(), b.dt());
  // step 0: bonds are stress-free, the force is the vdW pair's; later steps
  // add the bond forces and moments of the incremental law
  double worst_f = 0, worst_t = 0;  // largest relative differences, for stability case 8 (docs/validation.md)
  for (int step = 0; step < 6; ++step) {
    a.compute_forces();
    b.compute_forces();
    const HostState sa = a.download(), sb = b.download();
    const double fmax = max_abs(sa.force), tmax = max_abs(sa.torque);
    worst_f = std::max(worst_f, max_diff(sa.force, sb.force) / fmax);
    if (tmax > 0) worst_t = std::max(worst_t, max_diff(sa.torque, sb.torque) / tmax);
    ASSERT_GT(fmax, 1e-3) << "step " << step;
    if (step > 0) ASSERT_GT(tmax, 1e-3) << "step " << step;
    // coordinates differ by the fold (kL), so positions agree to ulp(kL) =
    // 3e-14 A and forces to ~1e-14 relative (Eq. (1): d ln F / d ln L ~ 10)
    EXPECT_LE(max_diff(sa.force, sb.force), 1e-13 * fmax) << "step " << step;
    EXPECT_LE(max_diff(sa.torque, sb.torque), 1e-13 * tmax) << "step " << step;
    const Thermo ta = a.thermo(), tb = b.thermo();
    EXPECT_NEAR(ta.energy("vdw"), tb.energy("vdw"), 1e-13 * std::fabs(ta.energy("vdw"))) << "step " << step;
    EXPECT_LT(ta.energy("vdw"), 0.0);
    a.advance();
    b.advance();
  }
  std::printf("[ %s ] across the boundary vs unwrapped, 6 steps: force %.2e, torque %.2e of the largest\n",
              TypeParam::name(), worst_f, worst_t);
}

TYPED_TEST(Periodic, RunWithFoldingAtRebuildsTracksTheUnwrappedRun) {
  // a 1 A skin rebuilds (and folds) the periodic copy often
  const Scene open = parse_paper_scene(crossing_tubes(false, "1 A"), "open");
  const Scene periodic = parse_paper_scene(crossing_tubes(true, "1 A"), "periodic");
  HostSystem ha = build_system(open), hb = build_system(periodic);
  set_motion(ha, 9, 1.0);
  set_motion(hb, 9, 1.0);
  Simulation<TypeParam> a(open, ha), b(periodic, hb);
  for (int k = 0; k < 1000; ++k) {
    a.step();
    b.step();
  }
  a.compute_forces();
  b.compute_forces();
  EXPECT_GE(b.vdw()->neighbors().builds(), 5);
  const HostState sa = a.download(), sb = b.download();
  // round-off of coordinates near kL (3e-14 A) per step, 1000 steps: far below 1e-9 A
  for (int i = 0; i < ha.n; ++i) {
    for (int c = 0; c < 3; ++c) {
      const double L = c == 0 ? kL : 150.0;
      EXPECT_LT(std::fabs(image(sb.x[3 * i + c] - sa.x[3 * i + c], L)), 1e-9) << "element " << i << " axis " << c;
    }
    // folded into the box by the last rebuild, give or take the skin
    EXPECT_GE(sb.x[3 * i], -1.0);
    EXPECT_LT(sb.x[3 * i], kL + 1.0);
  }
  const Thermo ta = a.thermo(), tb = b.thermo();
  EXPECT_NEAR(ta.energy("bond"), tb.energy("bond"), 1e-8 * std::fabs(ta.energy("bond")));
  EXPECT_NEAR(ta.energy("vdw"), tb.energy("vdw"), 1e-8 * std::fabs(ta.energy("vdw")));
  EXPECT_GT(ta.energy("bond"), 1e-3);
}

TYPED_TEST(Periodic, GeneratedFilmAndBundleRun) {
  for (const char* type : {"film", "bundle"}) {
    const std::string text = std::string("[scene]\nname = \"g\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n") +
                             "[generator]\ntype = \"" + type + "\"\nelements = 1000\n[[stage]]\nsteps = 30\n";
    const Scene sc = parse_paper_scene(text, "gen");
    const HostSystem h = build_system(sc);
    Simulation<TypeParam> sim(sc, h);
    cntdem::testing::run_stages(sim);
    sim.check_health();  // finite, no vdW choice overflow
    const Thermo t = sim.thermo();
    EXPECT_LT(t.energy("vdw"), 0.0) << type;
    EXPECT_TRUE(std::isfinite(t.total())) << type;
    EXPECT_GT(sim.vdw()->neighbors().pairs(), 10L * h.n) << type;
  }
}

TYPED_TEST(Periodic, BoxShorterThanTwiceTheListRadiusIsRefused) {
  const std::string text =
      cntdem::testing::straight_tube_toml(10, "\"bonds\", \"vdw\"",
                                          "[box]\nsize = [\"100 A\", \"300 A\", \"300 A\"]\nperiodic = [\"x\"]\n"
                                          "[[stage]]\nsteps = 1\n");
  const Scene sc = parse_paper_scene(text, "small.toml");
  const HostSystem h = build_system(sc);
  try {
    Simulation<TypeParam> sim(sc, h);
    FAIL() << "accepted a 100 A periodic edge";
  } catch (const SceneError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("small.toml: 'box'"), std::string::npos) << m;
    EXPECT_NE(m.find("along x"), std::string::npos) << m;
    EXPECT_NE(m.find("2 (vdW cutoff + skin) = 121.6"), std::string::npos) << m;
  }
}
