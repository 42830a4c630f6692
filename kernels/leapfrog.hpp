#pragma once
// Leapfrog integration (PFC's scheme): velocities live at half steps,
//   v(t+dt/2) = v(t-dt/2) + dt F(t)/m,   x(t+dt) = x(t) + dt v(t+dt/2),
// and likewise for the angular velocity of the (isotropic) spheres; the
// orientation is advanced by the exact rotation of omega*dt and renormalised.
// Kinematically driven components keep the velocity their driver set. The
// stability guard (stability_guard.hpp) freezes an element whose velocities
// leave the physical range, before they can overflow the state. Where the
// neighbour list watches the motion, the step also measures it (motion_watch.hpp).
#include "damping.hpp"
#include "kick_drift.hpp"
#include "motion_watch.hpp"
#include "stability_guard.hpp"
#include "system_state.hpp"
#include "vec3.hpp"

namespace cntdem {

template <class ExecSpace, bool kDamped>
KOKKOS_FORCEINLINE_FUNCTION void leapfrog_element(const int i, const double dt, const SystemState<ExecSpace>& s,
                                                  const Damping& d, const StabilityGuard<ExecSpace>& g) {
  if (g.frozen(i)) return;
  kick<ExecSpace, kDamped>(i, dt, s, d);
  if (g.trips(i, s.dof_mask(i), s.v, s.omega)) return;
  drift(i, dt, s);
}

template <bool kDamped>
constexpr const char* leapfrog_label() {
  return kDamped ? "cntdem::integrate::leapfrog_damped" : "cntdem::integrate::leapfrog";
}

template <class ExecSpace, bool kDamped>
void leapfrog_step(const SystemState<ExecSpace>& s, double dt, const Damping& damping,
                   const StabilityGuard<ExecSpace>& guard) {
  const SystemState<ExecSpace> st = s;
  const Damping d = damping;
  const StabilityGuard<ExecSpace> g = guard;
  Kokkos::parallel_for(
      leapfrog_label<kDamped>(), Kokkos::RangePolicy<ExecSpace>(0, s.n),
      KOKKOS_LAMBDA(const int i) { leapfrog_element<ExecSpace, kDamped>(i, dt, st, d, g); });
}

// The same step, measuring the motion watch (motion_watch.hpp) from the new positions: every
// element counts, frozen ones too, since they may have moved before they froze.
template <class ExecSpace, bool kDamped>
void leapfrog_step(const SystemState<ExecSpace>& s, double dt, const Damping& damping,
                   const StabilityGuard<ExecSpace>& guard, const MotionWatch<ExecSpace>& watch) {
  const SystemState<ExecSpace> st = s;
  const Damping d = damping;
  const StabilityGuard<ExecSpace> g = guard;
  const auto ref = watch.reference;
  const BoxImage box(s.box);
  Kokkos::parallel_reduce(
      leapfrog_label<kDamped>(), Kokkos::RangePolicy<ExecSpace>(0, s.n),
      KOKKOS_LAMBDA(const int i, double& m) {
        leapfrog_element<ExecSpace, kDamped>(i, dt, st, d, g);
        const double d2 = squared_displacement(st.x, ref, box, i);
        if (d2 > m) m = d2;
      },
      Kokkos::Max<double, DeviceOf<ExecSpace>>(watch.max2));
}

template <class ExecSpace>
void clear_forces(const SystemState<ExecSpace>& s) {
  auto f = s.force, t = s.torque;
  Kokkos::parallel_for(
      "cntdem::clear_forces", Kokkos::RangePolicy<ExecSpace>(0, s.n), KOKKOS_LAMBDA(const int i) {
        for (int c = 0; c < 3; ++c) {
          f(i, c) = 0;
          t(i, c) = 0;
        }
      });
}

}  // namespace cntdem
