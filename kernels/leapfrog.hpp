#pragma once
// Leapfrog integration (PFC's scheme): velocities live at half steps,
//   v(t+dt/2) = v(t-dt/2) + dt F(t)/m,   x(t+dt) = x(t) + dt v(t+dt/2),
// and likewise for the angular velocity of the (isotropic) spheres; the
// orientation is advanced by the exact rotation of omega*dt and renormalised.
// Kinematically driven components keep the velocity their driver set. The
// stability guard (stability_guard.hpp) freezes an element whose velocities
// leave the physical range, before they can overflow the state.
#include "damping.hpp"
#include "stability_guard.hpp"
#include "system_state.hpp"
#include "vec3.hpp"

namespace cntdem {

template <class ExecSpace, bool kDamped>
void leapfrog_step(const SystemState<ExecSpace>& s, double dt, const Damping& damping,
                   const StabilityGuard<ExecSpace>& guard) {
  auto x = s.x, v = s.v, w = s.omega, f = s.force, t = s.torque;
  auto q = s.q;
  auto mass = s.mass, inertia = s.inertia;
  auto mask = s.dof_mask;
  const Damping d = damping;
  const StabilityGuard<ExecSpace> g = guard;
  Kokkos::parallel_for(
      kDamped ? "cntdem::integrate::leapfrog_damped" : "cntdem::integrate::leapfrog",
      Kokkos::RangePolicy<ExecSpace>(0, s.n), KOKKOS_LAMBDA(const int i) {
        if (g.frozen(i)) return;
        const int m = mask(i);
        const double am = dt * kAccel / mass(i), ai = dt * kAccel / inertia(i);
        for (int c = 0; c < 3; ++c) {
          if (!(m & (1 << c))) {
            const double fc = kDamped ? d.apply(f(i, c), v(i, c), mass(i)) : f(i, c);
            v(i, c) += am * fc;
          }
          if (!(m & (8 << c))) {
            const double tc = kDamped ? d.apply(t(i, c), w(i, c), inertia(i)) : t(i, c);
            w(i, c) += ai * tc;
          }
        }
        if (g.trips(i, m, v, w)) return;
        for (int c = 0; c < 3; ++c) x(i, c) += dt * v(i, c);
        const Quat<double> dq = quat_from_rotation_vector(Vec3<double>{w(i, 0), w(i, 1), w(i, 2)} * dt);
        const Quat<double> qn = normalized(dq * Quat<double>{q(i, 0), q(i, 1), q(i, 2), q(i, 3)});
        q(i, 0) = qn.w; q(i, 1) = qn.x; q(i, 2) = qn.y; q(i, 3) = qn.z;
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
