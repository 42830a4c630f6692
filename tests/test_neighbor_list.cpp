// The cell-list neighbour list equals brute-force O(N^2) pair finding (at the
// minimum image where the box is periodic), pair for pair and in the same
// sorted order: on random configurations, on dense ones where every element
// sits in one or two cells (the list grows; nothing overflows), on sparse ones
// (the grid coarsens), and in periodic boxes with 1, 2, 3 and more cells per
// axis -- with fewer than 3 a cell must not be visited twice.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <set>
#include <type_traits>

#include "backend_harness.hpp"
#include "neighbor_list.hpp"
#include "row_policy.hpp"
#include "vdw_nearest.hpp"

using namespace cntdem;

namespace {

struct Placement {
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // elements uniform in [lo, hi) per axis,
  int cluster = 0;                              // except the first `cluster`, in [lo, lo + 100 A)
};

PeriodicBox make_box(const double lo[3], const double len[3], const int periodic[3]) {
  PeriodicBox b;
  for (int c = 0; c < 3; ++c) {
    b.lo[c] = lo[c];
    b.length[c] = len[c];
    b.periodic[c] = periodic[c];
  }
  return b;
}

// Builds the list and checks it against brute force; returns the list's cell counts.
template <class E>
std::array<int, 3> check_against_brute_force(int n, Placement where, int per_tube, NeighborParams p, unsigned seed,
                                             PeriodicBox box = {}) {
  auto s = allocate_state<E>(n, 0);
  s.box = box;
  auto x = Kokkos::create_mirror_view(s.x);
  auto tube = Kokkos::create_mirror_view(s.tube);
  auto index = Kokkos::create_mirror_view(s.index);
  std::mt19937 rng(seed);
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c)
      x(i, c) =
          std::uniform_real_distribution<double>(where.lo[c], i < where.cluster ? where.lo[c] + 100 : where.hi[c])(rng);
    tube(i) = i / per_tube;
    index(i) = i % per_tube;
  }
  Kokkos::deep_copy(s.x, x);
  Kokkos::deep_copy(s.tube, tube);
  Kokkos::deep_copy(s.index, index);
  // the chains bonded as the builder bonds them: consecutive elements of a tube (the list's
  // exclusion reads this topology; the brute force below uses (tube, index))
  std::vector<std::array<int, 2>> bonds;
  std::vector<int> tubes(n);
  for (int i = 0; i < n; ++i) {
    tubes[i] = tube(i);
    if (i > 0 && tube(i) == tube(i - 1)) bonds.push_back({i - 1, i});
  }
  set_chain_topology(s, chain_topology(n, bonds, tubes));

  NeighborList<E> nl(s, p);
  nl.build(s);
  auto off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.offsets());
  auto nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.neighbors());
  // the build folds positions into the periodic box; the pairs are the same
  // at the minimum image either way, but the folded ones are the ones listed
  auto xw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.x);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c)
      if (box.periodic[c]) {
        EXPECT_GE(xw(i, c), box.lo[c]) << "element " << i << " axis " << c;
        EXPECT_LE(xw(i, c), box.lo[c] + box.length[c]) << "element " << i << " axis " << c;
      }

  const double rc2 = (p.cutoff + p.skin) * (p.cutoff + p.skin);
  long expected_total = 0;
  for (int i = 0; i < n; ++i) {
    std::vector<int> brute;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      if (tube(i) == tube(j) && std::abs(index(i) - index(j)) < p.exclusion_index) continue;
      double dx = xw(j, 0) - xw(i, 0), dy = xw(j, 1) - xw(i, 1), dz = xw(j, 2) - xw(i, 2);
      box.minimum_image(dx, dy, dz);
      if (dx * dx + dy * dy + dz * dz < rc2) brute.push_back(j);
    }
    const std::vector<int> row(nb.data() + off(i), nb.data() + off(i + 1));
    EXPECT_EQ(row, brute) << "row of element " << i;  // same pairs, same (sorted) order
    if (row != brute) break;
    expected_total += static_cast<long>(brute.size());
  }
  EXPECT_EQ(nl.pairs(), expected_total);
  EXPECT_GT(expected_total, 0) << "the configuration should have pairs";
  std::printf("[ %s ] %d elements, %d x %d x %d cells: %ld pairs (%.0f per element), equal to brute force\n", E::name(),
              n, nl.cells(0), nl.cells(1), nl.cells(2), expected_total, static_cast<double>(expected_total) / n);
  return {nl.cells(0), nl.cells(1), nl.cells(2)};
}

const NeighborParams kParams{50.8, 5.0, 21};  // paper cutoff 2R, 5 A skin: list radius 55.8 A

}  // namespace

static_assert(std::is_same<NeighborOffset, std::int64_t>::value, "row offsets must be 64-bit (> 2^31 pairs at 1e7)");

CNTDEM_BACKEND_TEST_SUITE(NeighborListVsBruteForce);

TYPED_TEST(NeighborListVsBruteForce, RandomConfiguration) {
  check_against_brute_force<TypeParam>(1500, {{0, 0, 0}, {400, 400, 400}}, 50, kParams, 11);
}

TYPED_TEST(NeighborListVsBruteForce, DenseFewCells) {
  // 600 elements in a 30 A box: one or two cells hold everything
  check_against_brute_force<TypeParam>(600, {{0, 0, 0}, {30, 30, 30}}, 100, {50.8, 5.0, 3}, 12);
}

TYPED_TEST(NeighborListVsBruteForce, SparseBoxCoarsensCells) {
  // a few elements spread over a huge box (and a cluster of 100, so that
  // there are pairs): the grid is coarsened, still exact
  check_against_brute_force<TypeParam>(300, {{0, 0, 0}, {2e5, 2e5, 2e5}, 100}, 10, {50.8, 5.0, 2}, 13);
}

TYPED_TEST(NeighborListVsBruteForce, PeriodicAllAxesThreeCells) {
  // 200 A edges: 3 cells of 66.7 A per axis; elements start up to one box
  // edge outside the box, so the build must fold them in
  const double lo[3] = {-100, -100, -100}, len[3] = {200, 200, 200};
  const int per[3] = {1, 1, 1};
  const auto cells = check_against_brute_force<TypeParam>(1500, {{-300, -300, -300}, {300, 300, 300}}, 50, kParams, 21,
                                                          make_box(lo, len, per));
  EXPECT_EQ(cells, (std::array<int, 3>{3, 3, 3}));
}

TYPED_TEST(NeighborListVsBruteForce, PeriodicMixedCellCounts) {
  // 2, 3 and 5 cells along periodic x, y, z
  const double lo[3] = {0, 10, -50}, len[3] = {120, 180, 300};
  const int per[3] = {1, 1, 1};
  const auto cells = check_against_brute_force<TypeParam>(1200, {{0, 10, -50}, {120, 190, 250}}, 40, kParams, 22,
                                                          make_box(lo, len, per));
  EXPECT_EQ(cells, (std::array<int, 3>{2, 3, 5}));
}

TYPED_TEST(NeighborListVsBruteForce, PeriodicTwoCellsFilmLike) {
  // x, y periodic with 2 cells each (a cell's left and right neighbour are
  // the same cell), z open
  const double lo[3] = {0, 0, 0}, len[3] = {115, 130, 0};
  const int per[3] = {1, 1, 0};
  const auto cells =
      check_against_brute_force<TypeParam>(800, {{0, 0, -40}, {115, 130, 40}}, 20, kParams, 23, make_box(lo, len, per));
  EXPECT_EQ(cells[0], 2);
  EXPECT_EQ(cells[1], 2);
}

TYPED_TEST(NeighborListVsBruteForce, PeriodicOneCellAfterCoarsening) {
  // few elements spread far along open y and z: the grid coarsens until the
  // periodic x axis holds a single cell
  const double lo[3] = {0, 0, 0}, len[3] = {120, 0, 0};
  const int per[3] = {1, 0, 0};
  const auto cells = check_against_brute_force<TypeParam>(400, {{0, 0, 0}, {120, 3000, 3000}}, 10, {50.8, 5.0, 2}, 24,
                                                          make_box(lo, len, per));
  EXPECT_EQ(cells[0], 1);
}

TYPED_TEST(NeighborListVsBruteForce, DensePeriodicAcrossTheBoundary) {
  // 600 elements within 15 A of a periodic corner (on both sides of it): all
  // in a few cells, most pairs across the boundary
  const double lo[3] = {0, 0, 0}, len[3] = {120, 120, 120};
  const int per[3] = {1, 1, 1};
  check_against_brute_force<TypeParam>(600, {{-15, -15, -15}, {15, 15, 15}}, 100, {50.8, 5.0, 3}, 25,
                                       make_box(lo, len, per));
}

TYPED_TEST(NeighborListVsBruteForce, RefusesPeriodicBoxShorterThanTwiceTheListRadius) {
  auto s = allocate_state<TypeParam>(10, 0);
  s.box.periodic[1] = 1;
  s.box.length[1] = 100;  // < 2 x 55.8
  NeighborList<TypeParam> nl(s, kParams);
  try {
    nl.build(s);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("along y"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("111.6"), std::string::npos) << e.what();
  }
}

TYPED_TEST(NeighborListVsBruteForce, DisplacementCheckIgnoresFolding) {
  // an element folded across the boundary by the build has not moved
  auto s = allocate_state<TypeParam>(2, 0);
  s.box.periodic[0] = 1;
  s.box.length[0] = 200;
  auto x = Kokkos::create_mirror_view(s.x);
  x(0, 0) = 199.9;
  x(1, 0) = 50;
  x(1, 1) = 1;
  auto tube = Kokkos::create_mirror_view(s.tube);
  tube(1) = 1;
  Kokkos::deep_copy(s.x, x);
  Kokkos::deep_copy(s.tube, tube);
  NeighborList<TypeParam> nl(s, kParams);
  nl.build(s);
  // move element 0 across x = 200 by 0.2 A (less than half the skin)
  x(0, 0) = 200.1;
  Kokkos::deep_copy(s.x, x);
  EXPECT_FALSE(nl.needs_rebuild(s));
  nl.build(s);  // folds it to 0.1
  auto xw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.x);
  EXPECT_NEAR(xw(0, 0), 0.1, 1e-12);
  x(0, 0) = 199.0;  // 1.1 A from 0.1 through the boundary: still small
  Kokkos::deep_copy(s.x, x);
  EXPECT_FALSE(nl.needs_rebuild(s));
  x(0, 0) = 197.0;  // 3.1 A > skin / 2
  Kokkos::deep_copy(s.x, x);
  EXPECT_TRUE(nl.needs_rebuild(s));
}

// The lanes per row a GPU gets: the rule must keep the configurations the lane sweeps measured best
// on an H200 (perf/results/gpu/row_lanes_h200_*.md, h200_9942bcc_vs_f16b285/row_lanes_9942bcc.md),
// and the host always walks a row alone (which is what makes its sums run in row order).
TEST(RowPolicyLanes, FollowsTheRowCount) {
  using Gpu = RowPolicy<Kokkos::Serial>;  // gpu_lanes() is the same function on every backend
  // the multi rule (floor 4, the default fill): 32 lanes at 10^3 rows, 4 at 10^6 and 10^7
  EXPECT_EQ(Gpu::gpu_lanes(1000, 4), 32);
  EXPECT_EQ(Gpu::gpu_lanes(1000000, 4), 4);
  EXPECT_EQ(Gpu::gpu_lanes(10000000, 4), 4);
  // the nearest rule (floor 1, its own fill): 32 at 10^3 and 3000 rows, 4 at 3e4, 1 from 10^5 on
  const double fill = VdwNearest<Kokkos::Serial>::kFillThreads;
  EXPECT_EQ(Gpu::gpu_lanes(1000, 1, fill), 32);
  EXPECT_EQ(Gpu::gpu_lanes(3000, 1, fill), 32);
  EXPECT_EQ(Gpu::gpu_lanes(30000, 1, fill), 4);
  EXPECT_EQ(Gpu::gpu_lanes(100000, 1, fill), 1);
  EXPECT_EQ(Gpu::gpu_lanes(1000000, 1, fill), 1);
  EXPECT_EQ(Gpu::gpu_lanes(10000000, 1, fill), 1);
  int before = 32;  // more rows never get more lanes; always a power of two up to 32
  for (int rows : {0, 1, 999, 125000, 250001, 3000000, 100000000}) {
    const int l = Gpu::gpu_lanes(rows, 1);
    EXPECT_TRUE(l >= 1 && l <= before && (l & (l - 1)) == 0) << rows << " rows: " << l << " lanes";
    before = l;
  }
  EXPECT_EQ(RowPolicy<Kokkos::Serial>::for_rows(1000, 2).lanes, 1);
  EXPECT_EQ(RowPolicy<Kokkos::DefaultHostExecutionSpace>::for_rows(1000, 4).lanes, 1);
}
