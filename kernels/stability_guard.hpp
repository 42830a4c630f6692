#pragma once
// Stability guard, checked inside every position-update kernel. An explicit
// integrator above its critical step lets the stiffest mode grow
// geometrically (by a factor 2 to 7 per step at 1.5 dt_c; lever arms times
// forces overflow within ~80 steps), so a check at the run loop's health
// interval would often find inf/NaN already. Long before that, some element
// moves a whole bond length, or turns a radian, within one critical time step:
// no physical motion of a bonded chain does that (about ten times the speed of
// sound in a CNT). An element whose free velocities cross that limit is
// recorded with the step and frozen (its position and orientation are no
// longer advanced), so the state stays finite until the host reads the record
// at its next check and stops the run with a clear message. One comparison
// per element and step; no host synchronisation, no atomics (each element
// writes only its own record). Kinematically driven components are not
// checked: their velocity is whatever the driver prescribes.
#include "system_state.hpp"
#include "vec3.hpp"

#include <cmath>

namespace cntdem {

template <class ExecSpace>
struct StabilityGuard {
  using Steps = Kokkos::View<long*, DeviceOf<ExecSpace>>;
  Steps tripped;      // per element: the step at which it tripped, -1 = never
  double v2_max = 0;  // squared speed limit, (A/ps)^2
  double w2_max = 0;  // squared spin limit, (rad/ps)^2
  long step = 0;      // the step being taken

  StabilityGuard() = default;
  StabilityGuard(int n, double v_max, double w_max)
      : tripped("cntdem::guard::tripped", n), v2_max(v_max * v_max), w2_max(w_max * w_max) {
    Kokkos::deep_copy(tripped, -1L);
  }

  KOKKOS_INLINE_FUNCTION bool frozen(const int i) const { return tripped(i) >= 0; }

  // Records element i if its free velocities exceed the limits; true then.
  template <class V>
  KOKKOS_INLINE_FUNCTION bool trips(const int i, const int mask, const V& v, const V& w) const {
    double v2 = 0, w2 = 0;
    for (int c = 0; c < 3; ++c) {
      if (!(mask & (1 << c))) v2 += v(i, c) * v(i, c);
      if (!(mask & (8 << c))) w2 += w(i, c) * w(i, c);
    }
    // written as "not within" so that a NaN velocity trips too
    if (v2 <= v2_max && w2 <= w2_max) return false;
    tripped(i) = step;
    return true;
  }
};

struct GuardTrip {
  long step = -1;    // earliest step at which an element tripped, -1 = none
  int element = -1;  // the lowest such element
};

// The earliest trip, lowest element among those of that step (one key
// step * n + element, so the answer does not depend on the thread count).
template <class ExecSpace>
GuardTrip first_trip(const StabilityGuard<ExecSpace>& g) {
  auto tripped = g.tripped;
  const long n = static_cast<long>(tripped.extent(0));
  const long none = Kokkos::reduction_identity<long>::min();  // the largest long
  long key = none;
  Kokkos::parallel_reduce(
      "cntdem::observe::stability_guard", Kokkos::RangePolicy<ExecSpace>(0, static_cast<int>(n)),
      KOKKOS_LAMBDA(const int i, long& acc) {
        const long s = tripped(i);
        if (s >= 0 && s * n + i < acc) acc = s * n + i;
      },
      Kokkos::Min<long>(key));
  GuardTrip out;
  if (key != none) {
    out.step = key / n;
    out.element = static_cast<int>(key % n);
  }
  return out;
}

}  // namespace cntdem
