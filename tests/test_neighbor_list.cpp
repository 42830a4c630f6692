// The cell-list neighbour list equals brute-force O(N^2) pair finding, on a
// random configuration and on a dense one where every element sits in a few
// cells (the list grows; nothing overflows).
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "backend_harness.hpp"
#include "neighbor_list.hpp"

using namespace cntdem;

namespace {

template <class E>
void check_against_brute_force(int n, double box, int per_tube, NeighborParams p, unsigned seed) {
  auto s = allocate_state<E>(n, 0);
  auto x = Kokkos::create_mirror_view(s.x);
  auto tube = Kokkos::create_mirror_view(s.tube);
  auto index = Kokkos::create_mirror_view(s.index);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, box);
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) x(i, c) = u(rng);
    tube(i) = i / per_tube;
    index(i) = i % per_tube;
  }
  Kokkos::deep_copy(s.x, x);
  Kokkos::deep_copy(s.tube, tube);
  Kokkos::deep_copy(s.index, index);

  NeighborList<E> nl(s, p);
  nl.build(s);
  auto off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.offsets());
  auto nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.neighbors());

  const double rc2 = (p.cutoff + p.skin) * (p.cutoff + p.skin);
  long expected_total = 0;
  for (int i = 0; i < n; ++i) {
    std::vector<int> brute;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      if (tube(i) == tube(j) && std::abs(index(i) - index(j)) < p.exclusion_index) continue;
      double r2 = 0;
      for (int c = 0; c < 3; ++c) r2 += (x(i, c) - x(j, c)) * (x(i, c) - x(j, c));
      if (r2 < rc2) brute.push_back(j);
    }
    const std::vector<int> row(nb.data() + off(i), nb.data() + off(i + 1));
    ASSERT_EQ(row, brute) << "row of element " << i;  // same pairs, same (sorted) order
    expected_total += static_cast<long>(brute.size());
  }
  EXPECT_EQ(nl.pairs(), expected_total);
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(NeighborListVsBruteForce);

TYPED_TEST(NeighborListVsBruteForce, RandomConfiguration) {
  check_against_brute_force<TypeParam>(1500, 400.0, 50, {50.8, 5.0, 21}, 11);
}

TYPED_TEST(NeighborListVsBruteForce, DenseFewCells) {
  // 600 elements in a 30 A box: one or two cells hold everything
  check_against_brute_force<TypeParam>(600, 30.0, 100, {50.8, 5.0, 3}, 12);
}

TYPED_TEST(NeighborListVsBruteForce, SparseBoxCoarsensCells) {
  // a few elements spread over a huge box: the grid is coarsened, still exact
  check_against_brute_force<TypeParam>(300, 2e5, 10, {50.8, 5.0, 2}, 13);
}
