// The system generators (src/system/generators.cpp): a seed fixes the system
// bit for bit; the element count is within the stated tolerance of the
// request; every element lies in the box; bonded elements are T apart (at the
// minimum image); and each generator's no-overlap invariant holds: film --
// same-layer tubes never closer than L0, layers L0 apart; bundle -- a
// hexagonal lattice of spacing L0 = the Eq. (1) equilibrium; agglomerate --
// tubes never closer than L0.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "paper_scene.hpp"
#include "system/host_system.hpp"
#include "scene/scene.hpp"
#include "vdw_law.hpp"

using namespace cntdem;

namespace {

Scene generator_scene(const std::string& type, long elements, unsigned long long seed, const std::string& extra = "") {
  const std::string text =
      "[scene]\nname = \"g\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n"
      "[generator]\ntype = \"" +
      type + "\"\nelements = " + std::to_string(elements) + "\nseed = " + std::to_string(seed) +
      "\npreset = \"paper-mwcnt\"\n" + extra + "[[stage]]\nsteps = 1\n";
  return parse_paper_scene(text, "generator-test.toml");
}

HostSystem generate(const std::string& type, long elements, unsigned long long seed = 7,
                    const std::string& extra = "") {
  return build_system(generator_scene(type, elements, seed, extra));
}

double image(const HostSystem& h, int c, double d) {
  if (!h.box.periodic[c]) return d;
  const double L = h.box.hi[c] - h.box.lo[c];
  return d - L * std::floor(d / L + 0.5);
}

double distance2(const HostSystem& h, int i, int j) {
  double r2 = 0;
  for (int c = 0; c < 3; ++c) {
    const double d = image(h, c, h.x[3 * j + c] - h.x[3 * i + c]);
    r2 += d * d;
  }
  return r2;
}

const char* kTypes[] = {"film", "bundle", "agglomerate"};

// The count tolerance stated in configs/*.toml: within half a tube for film
// and agglomerate; the bundle's nx x ny columns within 5% at 10^3 elements
// and 0.5% from 10^5 on (plus half a tube).
long tolerance(const std::string& type, long requested, int tube_elements) {
  if (type != "bundle") return tube_elements / 2;
  return tube_elements / 2 + static_cast<long>((requested >= 100000 ? 0.005 : 0.05) * requested);
}

}  // namespace

TEST(Generators, SameSeedSameSystemOtherSeedOther) {
  for (const char* type : kTypes) {
    const HostSystem a = generate(type, 3000, 42), b = generate(type, 3000, 42), c = generate(type, 3000, 43);
    EXPECT_EQ(a.x, b.x) << type;  // bit for bit
    EXPECT_EQ(a.q, b.q) << type;
    EXPECT_EQ(a.bonds, b.bonds) << type;
    EXPECT_NE(a.x, c.x) << type;
  }
}

TEST(Generators, ElementCountWithinStatedTolerance) {
  for (const char* type : kTypes)
    for (long n : {1000L, 1700L, 4321L, 25000L, 100000L}) {
      const HostSystem h = generate(type, n);
      const int nt = h.generated.tube_elements;
      EXPECT_LE(std::labs(h.n - n), tolerance(type, n, nt)) << type << " requested " << n << " got " << h.n;
      EXPECT_EQ(h.generated.elements, h.n);
      EXPECT_EQ(h.generated.requested, n);
      EXPECT_EQ(static_cast<long>(h.tubes.size()) * nt, h.n) << type;
    }
}

TEST(Generators, ElementsInsideTheBoxAndBondsOneSpacingLong) {
  for (const char* type : kTypes) {
    const HostSystem h = generate(type, 5000);
    ASSERT_TRUE(h.box.given) << type;
    for (int i = 0; i < h.n; ++i)
      for (int c = 0; c < 3; ++c) {
        const double x = h.x[3 * i + c];
        ASSERT_GE(x, h.box.lo[c]) << type << " element " << i;
        if (h.box.periodic[c])
          ASSERT_LT(x, h.box.hi[c]) << type << " element " << i;
        else
          ASSERT_LE(x, h.box.hi[c]) << type << " element " << i;
      }
    const double T = h.types.at(0).spacing;
    ASSERT_EQ(h.bonds.size(), static_cast<std::size_t>(h.n) - h.tubes.size());
    for (const auto& b : h.bonds) {
      ASSERT_EQ(h.tube[b[0]], h.tube[b[1]]);
      ASSERT_EQ(h.index[b[1]], h.index[b[0]] + 1);
      // T to round-off of the coordinates (folding subtracts a box edge)
      ASSERT_NEAR(std::sqrt(distance2(h, b[0], b[1])), T, 1e-11 * T) << type << " bond " << b[0];
    }
  }
}

TEST(Generators, FilmLayersAreL0ApartAndSameLayerTubesNeverCloserThanL0) {
  const HostSystem h = generate("film", 6000);
  const double L0 = h.types.at(0).L0;
  const int layers = 4;
  EXPECT_TRUE(h.box.periodic[0] && h.box.periodic[1] && !h.box.periodic[2]);
  std::map<int, std::vector<int>> by_layer;
  for (int i = 0; i < h.n; ++i) {
    const double k = h.x[3 * i + 2] / L0 + 0.5 * (layers - 1);
    const int layer = static_cast<int>(std::lround(k));
    ASSERT_NEAR(k, layer, 1e-12) << "element " << i << " is not on a layer";
    ASSERT_GE(layer, 0);
    ASSERT_LT(layer, layers);
    by_layer[layer].push_back(i);
  }
  EXPECT_EQ(by_layer.size(), static_cast<std::size_t>(layers));
  for (const auto& t : h.tubes) EXPECT_EQ(t.direction[2], 0.0);  // in-plane
  double closest = 1e300;
  for (const auto& [layer, ids] : by_layer)
    for (std::size_t a = 0; a < ids.size(); ++a)
      for (std::size_t b = a + 1; b < ids.size(); ++b)
        if (h.tube[ids[a]] != h.tube[ids[b]]) closest = std::min(closest, distance2(h, ids[a], ids[b]));
  EXPECT_GE(std::sqrt(closest), L0);
  EXPECT_LT(std::sqrt(closest), 1.5 * L0);  // and the layers are dense enough to come close
}

TEST(Generators, BundleIsAHexagonalLatticeAtTheVdwEquilibrium) {
  const HostSystem h = generate("bundle", 6000);
  const TubeParams& p = h.types.at(0);
  // L0 is where Eq. (1) has zero slope: the generator takes it from the law
  VdwEq1 law;
  law.four_eps = 4.0 * p.eps_prime;
  law.A = p.A;
  law.B = p.B;
  law.r = p.tube_radius;
  law.D_switch = 0.25;
  law.finalize();
  double V, dV;
  law.energy(p.L0 / p.tube_radius - 2.0, V, dV);
  EXPECT_LT(std::fabs(dV), 1e-9 * std::fabs(V));
  EXPECT_NEAR(p.L0, 23.92, 0.01);  // hand estimate: L0 ~ 23.9 A
  EXPECT_TRUE(h.box.periodic[0] && h.box.periodic[1] && h.box.periodic[2]);
  EXPECT_NEAR(h.box.hi[2] - h.box.lo[2], (h.generated.tube_elements - 1) * p.spacing + p.L0, 1e-9);
  // lateral distances between tube columns (minimum image): six neighbours
  // at L0, none closer
  const std::size_t nt = h.tubes.size();
  for (std::size_t a = 0; a < nt; ++a) {
    EXPECT_EQ(h.tubes[a].direction, (Vector3{0, 0, 1}));
    const int ia = h.tubes[a].first;
    int at_L0 = 0;
    for (std::size_t b = 0; b < nt; ++b) {
      if (a == b) continue;
      const int ib = h.tubes[b].first;
      const double dx = image(h, 0, h.x[3 * ib] - h.x[3 * ia]), dy = image(h, 1, h.x[3 * ib + 1] - h.x[3 * ia + 1]);
      const double r = std::sqrt(dx * dx + dy * dy);
      ASSERT_GT(r, p.L0 * (1 - 1e-9)) << "columns " << a << ", " << b;
      if (r < p.L0 * (1 + 1e-9)) ++at_L0;
    }
    ASSERT_EQ(at_L0, 6) << "column " << a;
  }
}

TEST(Generators, AgglomerateTubesNeverCloserThanL0) {
  const HostSystem h = generate("agglomerate", 4000);
  const double L0 = h.types.at(0).L0;
  double closest = 1e300;
  for (int i = 0; i < h.n; ++i)
    for (int j = i + 1; j < h.n; ++j)
      if (h.tube[i] != h.tube[j]) closest = std::min(closest, distance2(h, i, j));
  EXPECT_GE(std::sqrt(closest), L0);
  for (int c = 0; c < 3; ++c) EXPECT_FALSE(h.box.periodic[c]);
  // isotropic directions: the mean |d_z| of random unit vectors is 1/2
  double mean = 0;
  for (const auto& t : h.tubes) mean += std::fabs(t.direction[2]) / h.tubes.size();
  EXPECT_NEAR(mean, 0.5, 0.15);  // 80 tubes: sd of the mean 0.032
}

TEST(Generators, ImpossibleSizesAreRefusedNamingTheKey) {
  auto expect = [](const std::string& type, long n, const std::string& extra, const std::string& key) {
    try {
      generate(type, n, 1, extra);
      ADD_FAILURE() << type << " " << n << " accepted";
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find("'generator." + key + "'"), std::string::npos) << e.what();
    }
  };
  expect("film", 150, "", "elements");                              // 3 tubes for 4 layers
  expect("film", 1000, "tube_elements = 200\n", "elements");        // box side shorter than a tube
  expect("bundle", 400, "", "elements");                            // 16 columns < 6 x 6
  expect("bundle", 5000, "tube_elements = 10\n", "tube_elements");  // z edge < 2 (cutoff + skin)
}
