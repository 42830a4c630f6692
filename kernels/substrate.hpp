#pragma once
// The substrate's forces: each element feels the wall through its own centre
// only (kernels/substrate_law.hpp), so one pass over the elements, no pairs,
// no atomics; its energy per element is kept for the thermo reduction.
#include "substrate_law.hpp"
#include "system_state.hpp"

namespace cntdem {

template <class ExecSpace>
void apply_substrate(const SystemState<ExecSpace>& s,
                     const SubstrateLaw<typename SystemState<ExecSpace>::mem_space>& law, const SubstrateWall& wall,
                     double time, const typename SystemState<ExecSpace>::Scalar& energy) {
  auto x = s.x;
  auto f = s.force;
  const auto l = law;
  const SubstrateWall w = wall;
  Kokkos::parallel_for(
      "cntdem::substrate::forces", Kokkos::RangePolicy<ExecSpace>(0, s.n), KOKKOS_LAMBDA(const int i) {
        double V, dVdH;
        if (!l.at_height(w.above(x(i, w.axis), time), V, dVdH)) {
          energy(i) = 0;
          return;
        }
        f(i, w.axis) -= w.sign * dVdH;
        energy(i) = V;
      });
}

}  // namespace cntdem
