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

// With a watch, the same kernel also measures it (motion_watch.hpp).
template <class ExecSpace, bool kDamped>
void leapfrog_step(const SystemState<ExecSpace>& s, double dt, const Damping& damping,
                   const StabilityGuard<ExecSpace>& guard, const MotionWatch<ExecSpace>* watch = nullptr) {
  const SystemState<ExecSpace> st = s;
  const Damping d = damping;
  const StabilityGuard<ExecSpace> g = guard;
  move_elements(
      kDamped ? "cntdem::integrate::leapfrog_damped" : "cntdem::integrate::leapfrog", s, watch,
      KOKKOS_LAMBDA(const int i) {
        if (g.frozen(i)) return;
        kick<ExecSpace, kDamped>(i, dt, st, d);
        if (g.trips(i, st.dof_mask(i), st.v, st.omega)) return;
        drift(i, dt, st);
      });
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
