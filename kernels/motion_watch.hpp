#pragma once
// How far the elements have moved from a reference (the neighbour list's build positions): the
// largest squared minimum-image distance of any element from its reference position. The
// integrator's move writes every position anyway, so it can measure this as it goes: the rebuild
// check then costs no kernel launch and no pass over the positions of its own, only the read of
// one number (on a GPU, the per-step read-back stays; the launch goes).
//
// The measure is kept only while nothing else has moved the elements since: `valid_for_step` is
// the step whose starting positions it measured, and the simulation sets it to -1 whenever
// something other than a measuring move writes positions (a box strain, a restore, a fault
// injected for a test). Where it is -1 the check measures the positions itself, so a stale value
// is never used.
#include "periodic_box.hpp"
#include "system_state.hpp"

namespace cntdem {

// The squared distance of element i from its reference position, through the minimum image:
// folding positions into a periodic box moves them by a box edge, which is not motion.
template <class Vec>
KOKKOS_INLINE_FUNCTION double squared_displacement(const Vec& x, const Vec& ref, const BoxImage& box, const int i) {
  double dx = x(i, 0) - ref(i, 0), dy = x(i, 1) - ref(i, 1), dz = x(i, 2) - ref(i, 2);
  box.minimum_image(dx, dy, dz);
  return dx * dx + dy * dy + dz * dz;
}

template <class ExecSpace>
struct MotionWatch {
  using Vec = typename SystemState<ExecSpace>::Vec;
  Vec reference;                                                                 // the positions measured from
  Kokkos::View<double, DeviceOf<ExecSpace>> max2{"cntdem::motion_watch::max2"};  // the measure, A^2
  long valid_for_step = -1;                                                      // -1: no valid measure

  // The measure, read back to the host (waits for the move that wrote it).
  double read() const {
    double m = 0;
    Kokkos::deep_copy(m, max2);
    return m;
  }
};

// Runs a move's per-element body over every element; given a watch, the same kernel then measures
// it from the positions the body wrote. Every element counts, frozen ones too: they may have moved
// before they froze.
template <class ExecSpace, class Body>
void move_elements(const char* label, const SystemState<ExecSpace>& s, const MotionWatch<ExecSpace>* watch,
                   const Body& body) {
  const Kokkos::RangePolicy<ExecSpace> all(0, s.n);
  if (!watch) {
    Kokkos::parallel_for(label, all, body);
    return;
  }
  const auto x = s.x, ref = watch->reference;
  const BoxImage box(s.box);
  Kokkos::parallel_reduce(
      label, all,
      KOKKOS_LAMBDA(const int i, double& m) {
        body(i);
        const double d2 = squared_displacement(x, ref, box, i);
        if (d2 > m) m = d2;
      },
      Kokkos::Max<double, DeviceOf<ExecSpace>>(watch->max2));
}

}  // namespace cntdem
