#pragma once
// Velocity Verlet with rotations, split in two kernels around the force
// evaluation so that velocities are known at full steps:
//   open:  v(t+dt/2) = v(t) + dt/2 F(t)/m,  x(t+dt) = x(t) + dt v(t+dt/2),
//          w(t+dt/2) = w(t) + dt/2 T(t)/I,  q(t+dt) = exp(dt w(t+dt/2)) q(t);
//   close: v(t+dt) = v(t+dt/2) + dt/2 F(t+dt)/m, likewise w.
// The elements are spheres: isotropic inertia, so the angular momentum is
// I w in any frame and there is no gyroscopic term; the free rotation over a
// step is then exactly the rotation by dt w (what NO_SQUISH's sequence of
// planar rotations reduces to), applied as a unit quaternion and renormalised.
// The positions follow the same trajectory as leapfrog; velocities, and so the
// kinetic energy and the damping forces, are at full steps.
// Kinematically driven components keep the velocity their driver set; the
// stability guard freezes an element whose velocities leave the physical range.
#include "damping.hpp"
#include "kick_drift.hpp"
#include "motion_watch.hpp"
#include "stability_guard.hpp"
#include "system_state.hpp"
#include "vec3.hpp"

namespace cntdem {

// Half kick with F(t), then the drift to t + dt; with a watch, also its measure (motion_watch.hpp).
template <class ExecSpace, bool kDamped>
void velocity_verlet_open(const SystemState<ExecSpace>& s, double dt, const Damping& damping,
                          const StabilityGuard<ExecSpace>& guard, const MotionWatch<ExecSpace>* watch = nullptr) {
  const SystemState<ExecSpace> st = s;
  const Damping d = damping;
  const StabilityGuard<ExecSpace> g = guard;
  move_elements(
      kDamped ? "cntdem::integrate::velocity_verlet_open_damped" : "cntdem::integrate::velocity_verlet_open", s, watch,
      KOKKOS_LAMBDA(const int i) {
        if (g.frozen(i)) return;
        kick<ExecSpace, kDamped>(i, 0.5 * dt, st, d);
        if (g.trips(i, st.dof_mask(i), st.v, st.omega)) return;
        drift(i, dt, st);
      });
}

// Half kick with F(t + dt): velocities at the full step.
template <class ExecSpace, bool kDamped>
void velocity_verlet_close(const SystemState<ExecSpace>& s, double dt, const Damping& damping,
                           const StabilityGuard<ExecSpace>& guard) {
  const SystemState<ExecSpace> st = s;
  const Damping d = damping;
  const StabilityGuard<ExecSpace> g = guard;
  Kokkos::parallel_for(
      kDamped ? "cntdem::integrate::velocity_verlet_close_damped" : "cntdem::integrate::velocity_verlet_close",
      Kokkos::RangePolicy<ExecSpace>(0, s.n), KOKKOS_LAMBDA(const int i) {
        if (g.frozen(i)) return;
        kick<ExecSpace, kDamped>(i, 0.5 * dt, st, d);
        g.trips(i, st.dof_mask(i), st.v, st.omega);
      });
}

}  // namespace cntdem
