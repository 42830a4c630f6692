#pragma once
// Folds element positions into the box along its periodic directions. Pair
// displacements go through minimum_image, so folding changes no force; it
// keeps coordinates bounded (cell binning, output) however far tubes drift.
#include "system_state.hpp"

namespace cntdem {

template <class ExecSpace>
void wrap_positions(const SystemState<ExecSpace>& s) {
  const PeriodicBox box = s.box;
  if (!box.any_periodic()) return;
  auto x = s.x;
  Kokkos::parallel_for(
      "cntdem::box::wrap_positions", Kokkos::RangePolicy<ExecSpace>(0, s.n), KOKKOS_LAMBDA(const int i) {
        for (int c = 0; c < 3; ++c) x(i, c) = box.wrap(c, x(i, c));
      });
}

}  // namespace cntdem
