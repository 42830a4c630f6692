#pragma once
// The bonds' virial: each bond's force on end j times its minimum-image
// separation d = x_j - x_i (kernels/virial.hpp), for either formulation (both
// keep the force on end j per bond). The bond moments are couples: they do
// not enter -dE/d(eps) at fixed orientations.
#include "system_state.hpp"
#include "virial.hpp"

namespace cntdem {

template <class ExecSpace>
Tensor3 bond_virial(const SystemState<ExecSpace>& s, const typename SystemState<ExecSpace>::Vec& force_j) {
  using mem = typename SystemState<ExecSpace>::mem_space;
  Kokkos::View<double* [9], mem> w("cntdem::bond::virial", s.n_bonds);
  auto x = s.x;
  auto ends = s.bond_ends;
  auto fj = force_j;
  const BoxImage box(s.box);
  Kokkos::parallel_for(
      "cntdem::bond::virial", Kokkos::RangePolicy<ExecSpace>(0, s.n_bonds), KOKKOS_LAMBDA(const int b) {
        const int i = ends(b, 0), j = ends(b, 1);
        const Vec3<double> d = box.minimum_image(Vec3<double>{x(j, 0) - x(i, 0), x(j, 1) - x(i, 1), x(j, 2) - x(i, 2)});
        add_virial_row(w, b, Vec3<double>{fj(b, 0), fj(b, 1), fj(b, 2)}, d);
      });
  return sum_virial_rows<ExecSpace>(w, "cntdem::bond::virial_sum");
}

}  // namespace cntdem
