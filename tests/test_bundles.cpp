// Bundle detection (find_bundles) on hand-built layouts with exact expected
// graphs, and on random tube-like chains against a brute-force O(n^2) reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>

#include "analysis/bundle_analysis.hpp"

using namespace cntdem;

namespace {

constexpr double T = 5.06;  // A, element spacing along a tube

struct Layout {
  std::vector<double> x;
  std::vector<int> tube;
  int n_tubes = 0;
  // a straight tube of n elements from p0 along the unit direction e
  void line(int n, std::array<double, 3> p0, std::array<double, 3> e) {
    for (int i = 0; i < n; ++i) x.insert(x.end(), {p0[0] + i * T * e[0], p0[1] + i * T * e[1], p0[2] + i * T * e[2]});
    tube.insert(tube.end(), n, n_tubes++);
  }
};

BundleParams params(double d, double f = 0.2) {
  BundleParams p;
  p.contact_distance = d;
  p.min_fraction = f;
  return p;
}

// Brute force over all element pairs, minimum image by nearbyint on the raw
// difference (a different route from the cell list's folding). The fraction
// is the exact rational num/den, so the threshold test has no rounding.
BundleStats reference(const std::vector<double>& x, const std::vector<int>& tube, int n_tubes, const BundleBox& box,
                      double d, long num, long den, long* touching = nullptr) {
  const std::size_t n = tube.size();
  std::vector<char> contact(n * n_tubes, 0);  // element i has a contact in tube u
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      if (tube[i] == tube[j]) continue;
      double r2 = 0;
      for (int a = 0; a < 3; ++a) {
        double dx = x[3 * i + a] - x[3 * j + a];
        if (box.periodic[a]) dx -= box.length[a] * std::nearbyint(dx / box.length[a]);
        r2 += dx * dx;
      }
      if (r2 < d * d) contact[i * n_tubes + tube[j]] = contact[j * n_tubes + tube[i]] = 1;
    }
  std::vector<long> count(n_tubes * n_tubes, 0), size(n_tubes, 0);
  for (std::size_t i = 0; i < n; ++i) {
    ++size[tube[i]];
    for (int u = 0; u < n_tubes; ++u) count[tube[i] * n_tubes + u] += contact[i * n_tubes + u];
  }
  std::vector<std::vector<int>> adj(n_tubes);
  BundleStats s;
  if (touching) *touching = 0;
  for (int t = 0; t < n_tubes; ++t)
    for (int u = t + 1; u < n_tubes; ++u) {
      if (touching && count[t * n_tubes + u] > 0) ++*touching;
      if ((count[t * n_tubes + u] > 0 && count[t * n_tubes + u] * den >= num * size[t]) ||
          (count[u * n_tubes + t] > 0 && count[u * n_tubes + t] * den >= num * size[u])) {
        adj[t].push_back(u);
        adj[u].push_back(t);
        ++s.contact_pairs;
      }
    }
  std::vector<int> comp(n_tubes, -1), comp_size;
  for (int t = 0; t < n_tubes; ++t) {  // depth-first components in ascending lowest tube id
    if (comp[t] >= 0) continue;
    const int c = static_cast<int>(comp_size.size());
    comp_size.push_back(0);
    std::vector<int> stack{t};
    comp[t] = c;
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      ++comp_size[c];
      for (int w : adj[v])
        if (comp[w] < 0) comp[w] = c, stack.push_back(w);
    }
  }
  std::vector<int> bundle_id(comp_size.size(), -1);
  s.bundle_of_tube.assign(n_tubes, -1);
  for (int t = 0; t < n_tubes; ++t) {
    if (comp_size[comp[t]] < 2) continue;
    if (bundle_id[comp[t]] < 0) bundle_id[comp[t]] = s.bundles++;
    s.bundle_of_tube[t] = bundle_id[comp[t]];
  }
  for (int sz : comp_size) s.largest = std::max(s.largest, sz);
  s.size_histogram.assign(s.largest + 1, 0);
  for (int sz : comp_size) ++s.size_histogram[sz];
  return s;
}

// Tube-like random chains in a box of edge Lb: 60 tubes of up to 20..47
// elements (~1800 in all), 40 doing a persistent random walk, unfolded (they
// leave the box); every third tube follows part of the previous one at a random
// offset of 18..34 A with noise, so that pairs near and across the fraction threshold are common.
// Elements are shuffled so tubes are interleaved in the input.
Layout random_chains(unsigned seed, double Lb) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  std::normal_distribution<double> gauss(0, 1);
  std::vector<std::vector<std::array<double, 3>>> paths;
  for (int t = 0; t < 60; ++t) {
    const int n = 20 + (t * 7) % 28;
    std::vector<std::array<double, 3>> path;
    if (t % 3 == 2) {  // follower: the previous path, shifted sideways
      const auto& prev = paths.back();
      std::array<double, 3> off{gauss(rng), gauss(rng), gauss(rng)};
      const double len = std::sqrt(off[0] * off[0] + off[1] * off[1] + off[2] * off[2]);
      const double want = 18 + 16 * uni(rng);
      const std::size_t start = static_cast<std::size_t>(uni(rng) * prev.size() / 2);
      for (std::size_t i = start; i < prev.size() && path.size() < static_cast<std::size_t>(n); ++i)
        path.push_back({prev[i][0] + off[0] * want / len + gauss(rng), prev[i][1] + off[1] * want / len + gauss(rng),
                        prev[i][2] + off[2] * want / len + gauss(rng)});
    } else {
      std::array<double, 3> p{Lb * uni(rng), Lb * uni(rng), Lb * uni(rng)}, e{gauss(rng), gauss(rng), gauss(rng)};
      for (int i = 0; i < n; ++i) {
        const double len = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        for (int a = 0; a < 3; ++a) e[a] /= len;
        path.push_back(p);
        for (int a = 0; a < 3; ++a) p[a] += T * e[a], e[a] += 0.2 * gauss(rng);
      }
    }
    paths.push_back(path);
  }
  std::vector<std::pair<int, std::array<double, 3>>> all;
  for (int t = 0; t < 60; ++t)
    for (const auto& q : paths[t]) all.push_back({t, q});
  std::shuffle(all.begin(), all.end(), rng);
  Layout l;
  l.n_tubes = 60;
  for (const auto& [t, q] : all) {
    l.x.insert(l.x.end(), q.begin(), q.end());
    l.tube.push_back(t);
  }
  return l;
}

void expect_same(const BundleStats& got, const BundleStats& want) {
  EXPECT_EQ(got.bundle_of_tube, want.bundle_of_tube);
  EXPECT_EQ(got.size_histogram, want.size_histogram);
  EXPECT_EQ(got.contact_pairs, want.contact_pairs);
  EXPECT_EQ(got.bundles, want.bundles);
  EXPECT_EQ(got.largest, want.largest);
}

}  // namespace

TEST(Bundles, ThreeParallelTubesFormOneBundle) {
  // y = 0, 24, 48: neighbours at 24 < 26 A (every element of each in contact),
  // the outer two 48 A apart (no contact): edges 0-1 and 1-2, one chain of 3.
  Layout l;
  for (int k = 0; k < 3; ++k) l.line(30, {0, 24.0 * k, 0}, {1, 0, 0});
  const BundleStats s = find_bundles(l.x, l.tube, l.n_tubes, BundleBox{}, params(26));
  EXPECT_EQ(s.bundles, 1);
  EXPECT_EQ(s.largest, 3);
  EXPECT_EQ(s.contact_pairs, 2);
  EXPECT_EQ(s.bundle_of_tube, (std::vector<int>{0, 0, 0}));
  EXPECT_EQ(s.size_histogram, (std::vector<long>{0, 0, 0, 1}));
  EXPECT_DOUBLE_EQ(s.fraction_in_bundles, 1.0);
  EXPECT_DOUBLE_EQ(s.mean_tubes_per_bundle, 3.0);
}

TEST(Bundles, CrossingTubesAreNotABundle) {
  // A along x through the origin, B along y at z = 24 through x = 0: element
  // (x_i, 0, 0) of A is within 26 A of B only if x_i^2 + 24^2 < 26^2, |x_i| < 10,
  // i.e. x_i in {-5.06, 0, 5.06}: 3 of 30 = 0.1 on either side. C is far away.
  Layout l;
  l.line(30, {-15 * T, 0, 0}, {1, 0, 0});
  l.line(30, {0, -15 * T, 24}, {0, 1, 0});
  l.line(30, {0, 0, 1000}, {1, 0, 0});
  const BundleStats s = find_bundles(l.x, l.tube, l.n_tubes, BundleBox{}, params(26, 0.2));
  EXPECT_EQ(s.bundles, 0);
  EXPECT_EQ(s.contact_pairs, 0);
  EXPECT_EQ(s.largest, 1);
  EXPECT_EQ(s.bundle_of_tube, (std::vector<int>{-1, -1, -1}));
  EXPECT_EQ(s.size_histogram, (std::vector<long>{0, 3}));
  EXPECT_DOUBLE_EQ(s.fraction_in_bundles, 0.0);
  EXPECT_DOUBLE_EQ(s.mean_tubes_per_bundle, 0.0);
  // the threshold is inclusive: 3 of 30 reaches min_fraction 0.1 exactly
  const BundleStats at = find_bundles(l.x, l.tube, l.n_tubes, BundleBox{}, params(26, 0.1));
  EXPECT_EQ(at.bundle_of_tube, (std::vector<int>{0, 0, -1}));
  EXPECT_EQ(at.size_histogram, (std::vector<long>{0, 1, 1}));
}

TEST(Bundles, BundleAcrossThePeriodicBoundary) {
  // y = lo + 1 and y = lo + L - 23: 76 A apart directly, 24 A through the edge.
  BundleBox box;
  box.lo = {-50, -30, 0};
  box.length = {1000, 100, 100};
  for (const double shift : {0.0, 100.0, -200.0}) {  // B unfolded by whole periods
    Layout l;
    l.line(30, {0, -29, 50}, {1, 0, 0});
    l.line(30, {0, 47 + shift, 50}, {1, 0, 0});
    box.periodic = {false, true, false};
    const BundleStats s = find_bundles(l.x, l.tube, l.n_tubes, box, params(26));
    EXPECT_EQ(s.bundle_of_tube, (std::vector<int>{0, 0})) << "shift " << shift;
    EXPECT_EQ(s.contact_pairs, 1);
    box.periodic = {true, true, true};  // x and z periodic too: nothing changes (L/2 > 26 A)
    EXPECT_EQ(find_bundles(l.x, l.tube, l.n_tubes, box, params(26)).bundle_of_tube, (std::vector<int>{0, 0}));
    box.periodic = {false, false, false};
    const BundleStats open = find_bundles(l.x, l.tube, l.n_tubes, box, params(26));
    EXPECT_EQ(open.bundle_of_tube, (std::vector<int>{-1, -1})) << "shift " << shift;
    EXPECT_EQ(open.contact_pairs, 0);
  }
}

TEST(Bundles, ShortTubeAlongALongOneIsBundledByItsOwnFraction) {
  // Long: 200 elements; short: 10 elements 24 A beside long elements 95..104.
  // Short: 10/10 in contact. Long: 94..105 (the ends at 5.06 A along are at
  // 24.53 A, the next at 26.05 A) = 12/200 = 0.06 < 0.2. Either side suffices.
  Layout l;
  l.line(200, {0, 0, 0}, {1, 0, 0});
  l.line(10, {95 * T, 24, 0}, {1, 0, 0});
  const BundleStats s = find_bundles(l.x, l.tube, l.n_tubes, BundleBox{}, params(26));
  EXPECT_EQ(s.bundle_of_tube, (std::vector<int>{0, 0}));
  EXPECT_EQ(s.contact_pairs, 1);
  // at min_fraction 1 the short tube still passes (10/10) ...
  EXPECT_EQ(find_bundles(l.x, l.tube, l.n_tubes, BundleBox{}, params(26, 1.0)).bundles, 1);
  // ... and with the short tube cut to elements 0..4 half away from the long
  // one it drops to 5/10 < 0.6, while the long tube has 7/200 (94..100): no bundle
  Layout m;
  m.line(200, {0, 0, 0}, {1, 0, 0});
  m.line(10, {95 * T, 24, 0}, {1, 0, 0});
  for (int i = 5; i < 10; ++i) m.x[3 * (200 + i) + 2] = 100;
  EXPECT_EQ(find_bundles(m.x, m.tube, m.n_tubes, BundleBox{}, params(26, 0.6)).bundles, 0);
  EXPECT_EQ(find_bundles(m.x, m.tube, m.n_tubes, BundleBox{}, params(26, 0.5)).bundles, 1);
}

TEST(Bundles, FractionThresholdIsInclusiveDespiteRounding) {
  // 100-element tubes A and B, 55 elements of B beside elements 0..54 of A at
  // 24 A (the diagonal neighbours at 24.53 A are beyond 24.4 A), the other 45
  // far away: 55/100 on both sides, exactly 0.55, though 0.55 * 100 evaluates
  // to 55.00000000000001 in double.
  Layout l;
  l.line(100, {0, 0, 0}, {1, 0, 0});
  l.line(100, {0, 24, 0}, {1, 0, 0});
  for (int i = 55; i < 100; ++i) l.x[3 * (100 + i) + 2] = 500;
  EXPECT_EQ(find_bundles(l.x, l.tube, l.n_tubes, BundleBox{}, params(24.4, 0.55)).contact_pairs, 1);
  EXPECT_EQ(find_bundles(l.x, l.tube, l.n_tubes, BundleBox{}, params(24.4, 0.5500001)).contact_pairs, 0);
}

TEST(Bundles, FarOutlierCostsNoPrecision) {
  // The layout above plus a one-element tube 1e16 A away on an open axis: the
  // cells span 1e16 A (x - lo there has a 2 A rounding step), but distances
  // use the raw positions, so the 24 A / 24.53 A distinction survives.
  Layout l;
  l.line(100, {0, 0, 0}, {1, 0, 0});
  l.line(100, {0, 24, 0}, {1, 0, 0});
  for (int i = 55; i < 100; ++i) l.x[3 * (100 + i) + 2] = 500;
  l.line(1, {-1e16, 0, 0}, {1, 0, 0});
  const BundleStats s = find_bundles(l.x, l.tube, l.n_tubes, BundleBox{}, params(24.4, 0.55));
  EXPECT_EQ(s.bundle_of_tube, (std::vector<int>{0, 0, -1}));
  EXPECT_EQ(find_bundles(l.x, l.tube, l.n_tubes, BundleBox{}, params(24.4, 0.5500001)).contact_pairs, 0);
}

TEST(Bundles, TwoBundlesOfTwoAndTwoSingles) {
  // Parallel tubes along x, placed in the (y, z) plane: {1, 3} at (100, 0) and
  // (124, 0); {2, 5} at (0, 100) and (0, 124); singles 0 at (0, 0) and 4 at
  // (100, 100), at least sqrt(24^2 + 100^2) = 103 A from anything else.
  const std::array<std::array<double, 2>, 6> yz{{{0, 0}, {100, 0}, {0, 100}, {124, 0}, {100, 100}, {0, 124}}};
  Layout l;
  for (const auto& q : yz) l.line(30, {0, q[0], q[1]}, {1, 0, 0});
  const BundleStats s = find_bundles(l.x, l.tube, l.n_tubes, BundleBox{}, params(26));
  EXPECT_EQ(s.bundles, 2);
  EXPECT_EQ(s.bundle_of_tube, (std::vector<int>{-1, 0, 1, 0, -1, 1}));  // {1,3} has the lower id
  EXPECT_EQ(s.size_histogram, (std::vector<long>{0, 2, 2}));
  EXPECT_EQ(s.largest, 2);
  EXPECT_EQ(s.contact_pairs, 2);
  EXPECT_DOUBLE_EQ(s.mean_tubes_per_bundle, 2.0);
  EXPECT_DOUBLE_EQ(s.fraction_in_bundles, 4.0 / 6.0);
}

TEST(Bundles, EmptyInputs) {
  const BundleStats none = find_bundles({}, {}, 0, BundleBox{}, params(26));
  EXPECT_EQ(none.largest, 0);
  EXPECT_EQ(none.size_histogram, (std::vector<long>{0}));
  EXPECT_DOUBLE_EQ(none.fraction_in_bundles, 0.0);
  // tubes without elements are single tubes
  const BundleStats empty_tubes = find_bundles({}, {}, 3, BundleBox{}, params(26));
  EXPECT_EQ(empty_tubes.largest, 1);
  EXPECT_EQ(empty_tubes.size_histogram, (std::vector<long>{0, 3}));
  EXPECT_EQ(empty_tubes.bundle_of_tube, (std::vector<int>{-1, -1, -1}));
}

TEST(Bundles, RandomChainsMatchBruteForce) {
  struct Case {
    std::array<bool, 3> periodic;
    double d;
    long num, den;
  };
  const Case cases[] = {{{true, true, true}, 26, 1, 5},
                        {{true, true, true}, 26, 1, 20},
                        {{true, true, true}, 40, 1, 2},
                        {{true, true, false}, 26, 1, 5},
                        {{false, false, false}, 26, 1, 5}};
  for (const unsigned seed : {1u, 2u, 3u}) {
    const Layout l = random_chains(seed, 450);
    for (const Case& c : cases) {
      BundleBox box;
      box.lo = {0, 0, 0};
      box.length = {450, 450, 450};
      box.periodic = c.periodic;
      const BundleParams p = params(c.d, static_cast<double>(c.num) / c.den);
      long touching = 0;
      const BundleStats want = reference(l.x, l.tube, l.n_tubes, box, c.d, c.num, c.den, &touching);
      SCOPED_TRACE("seed " + std::to_string(seed) + ", d " + std::to_string(c.d) + ", f " + std::to_string(c.num) +
                   "/" + std::to_string(c.den) + ", periodic z " + std::to_string(c.periodic[2]));
      const BundleStats got = find_bundles(l.x, l.tube, l.n_tubes, box, p);
      expect_same(got, want);
      // the layout is not trivial: some edges, some touching pairs below the
      // fraction, some single tubes
      EXPECT_GT(want.contact_pairs, 3);
      if (c.num * 5 >= c.den) {
        EXPECT_GT(touching, want.contact_pairs);
      }
      EXPECT_GE(want.size_histogram.size(), 2u);
      EXPECT_GT(want.size_histogram[1], 0);
      // the same positions moved by whole periods give the same graph
      Layout moved = l;
      for (std::size_t i = 0; i < moved.tube.size(); ++i)
        for (int a = 0; a < 3; ++a)
          if (box.periodic[a]) moved.x[3 * i + a] += box.length[a] * static_cast<double>(static_cast<int>(i % 5) - 2);
      expect_same(find_bundles(moved.x, moved.tube, moved.n_tubes, box, p), want);
    }
  }
}

TEST(Bundles, ResultIndependentOfElementOrder) {
  const Layout l = random_chains(7, 300);
  BundleBox box;
  box.length = {300, 300, 300};
  box.periodic = {true, true, true};
  const BundleStats a = find_bundles(l.x, l.tube, l.n_tubes, box, params(26));
  std::vector<std::size_t> perm(l.tube.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::reverse(perm.begin(), perm.end());
  Layout r;
  r.n_tubes = l.n_tubes;
  for (const std::size_t i : perm) {
    r.x.insert(r.x.end(), {l.x[3 * i], l.x[3 * i + 1], l.x[3 * i + 2]});
    r.tube.push_back(l.tube[i]);
  }
  const BundleStats b = find_bundles(r.x, r.tube, r.n_tubes, box, params(26));
  expect_same(b, a);
  EXPECT_DOUBLE_EQ(b.fraction_in_bundles, a.fraction_in_bundles);
  EXPECT_DOUBLE_EQ(b.mean_tubes_per_bundle, a.mean_tubes_per_bundle);
}

TEST(Bundles, SparseSystemOverAHugeOpenExtentMatchesBruteForce) {
  // A few tubes moved 1e7 A away on open axes: the dense grid would need
  // ~1e15 cells, so the cells are hashed; the graph must not change.
  Layout l = random_chains(4, 300);
  for (std::size_t i = 0; i < l.tube.size(); ++i)
    if (l.tube[i] % 10 == 3 || l.tube[i] % 10 == 4 || l.tube[i] % 10 == 5) {
      l.x[3 * i] += 1e7;
      l.x[3 * i + 2] -= 1e7;
    }
  BundleBox box;
  box.length = {0, 300, 0};
  box.periodic = {false, true, false};
  const BundleStats want = reference(l.x, l.tube, l.n_tubes, box, 26, 1, 5);
  expect_same(find_bundles(l.x, l.tube, l.n_tubes, box, params(26)), want);
  EXPECT_GT(want.contact_pairs, 3);
}

TEST(Bundles, BadInputThrows) {
  Layout l;
  l.line(10, {0, 0, 0}, {1, 0, 0});
  l.line(10, {0, 24, 0}, {1, 0, 0});
  const BundleBox open;
  EXPECT_NO_THROW(find_bundles(l.x, l.tube, 2, open, params(26)));
  {  // size mismatch
    std::vector<double> x = l.x;
    x.push_back(0);
    EXPECT_THROW(find_bundles(x, l.tube, 2, open, params(26)), std::invalid_argument);
  }
  {  // tube id out of range, both ends
    std::vector<int> t = l.tube;
    t[3] = 2;
    EXPECT_THROW(find_bundles(l.x, t, 2, open, params(26)), std::invalid_argument);
    t[3] = -1;
    EXPECT_THROW(find_bundles(l.x, t, 2, open, params(26)), std::invalid_argument);
  }
  {  // non-finite positions
    std::vector<double> x = l.x;
    x[7] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(find_bundles(x, l.tube, 2, open, params(26)), std::invalid_argument);
    x[7] = std::numeric_limits<double>::infinity();
    EXPECT_THROW(find_bundles(x, l.tube, 2, open, params(26)), std::invalid_argument);
  }
  EXPECT_THROW(find_bundles(l.x, l.tube, 2, open, params(0)), std::invalid_argument);
  EXPECT_THROW(find_bundles(l.x, l.tube, 2, open, params(-1)), std::invalid_argument);
  EXPECT_THROW(find_bundles(l.x, l.tube, 2, open, params(26, 0)), std::invalid_argument);
  EXPECT_THROW(find_bundles(l.x, l.tube, 2, open, params(26, 1.5)), std::invalid_argument);
  BundleBox box;
  box.periodic = {false, true, false};
  box.length = {0, 51.9, 0};  // < 2 * 26
  EXPECT_THROW(find_bundles(l.x, l.tube, 2, box, params(26)), std::invalid_argument);
  box.length = {0, 0, 0};
  EXPECT_THROW(find_bundles(l.x, l.tube, 2, box, params(26)), std::invalid_argument);
  box.length = {0, 52, 0};  // exactly 2 * contact_distance is allowed
  EXPECT_NO_THROW(find_bundles(l.x, l.tube, 2, box, params(26)));
}
