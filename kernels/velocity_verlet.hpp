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
#include "stability_guard.hpp"
#include "system_state.hpp"
#include "vec3.hpp"

namespace cntdem {

// Half kick of the free degrees of freedom by dt/2 (damped with the
// velocities at hand when kDamped).
template <class ExecSpace, bool kDamped>
KOKKOS_INLINE_FUNCTION void half_kick(const int i, const double half_dt, const SystemState<ExecSpace>& s,
                                      const Damping& d) {
  const int m = s.dof_mask(i);
  const double am = half_dt * kAccel / s.mass(i), ai = half_dt * kAccel / s.inertia(i);
  for (int c = 0; c < 3; ++c) {
    if (!(m & (1 << c))) {
      const double fc = kDamped ? d.apply(s.force(i, c), s.v(i, c), s.mass(i)) : s.force(i, c);
      s.v(i, c) += am * fc;
    }
    if (!(m & (8 << c))) {
      const double tc = kDamped ? d.apply(s.torque(i, c), s.omega(i, c), s.inertia(i)) : s.torque(i, c);
      s.omega(i, c) += ai * tc;
    }
  }
}

// Half kick with F(t), then the drift to t + dt.
template <class ExecSpace, bool kDamped>
void velocity_verlet_open(const SystemState<ExecSpace>& s, double dt, const Damping& damping,
                          const StabilityGuard<ExecSpace>& guard) {
  const SystemState<ExecSpace> st = s;
  const Damping d = damping;
  const StabilityGuard<ExecSpace> g = guard;
  Kokkos::parallel_for(
      kDamped ? "cntdem::integrate::velocity_verlet_open_damped" : "cntdem::integrate::velocity_verlet_open",
      Kokkos::RangePolicy<ExecSpace>(0, s.n), KOKKOS_LAMBDA(const int i) {
        if (g.frozen(i)) return;
        half_kick<ExecSpace, kDamped>(i, 0.5 * dt, st, d);
        if (g.trips(i, st.dof_mask(i), st.v, st.omega)) return;
        for (int c = 0; c < 3; ++c) st.x(i, c) += dt * st.v(i, c);
        const Quat<double> dq =
            quat_from_rotation_vector(Vec3<double>{st.omega(i, 0), st.omega(i, 1), st.omega(i, 2)} * dt);
        const Quat<double> qn = normalized(dq * Quat<double>{st.q(i, 0), st.q(i, 1), st.q(i, 2), st.q(i, 3)});
        st.q(i, 0) = qn.w; st.q(i, 1) = qn.x; st.q(i, 2) = qn.y; st.q(i, 3) = qn.z;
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
      Kokkos::RangePolicy<ExecSpace>(0, s.n),
      KOKKOS_LAMBDA(const int i) {
        if (g.frozen(i)) return;
        half_kick<ExecSpace, kDamped>(i, 0.5 * dt, st, d);
        g.trips(i, st.dof_mask(i), st.v, st.omega);
      });
}

}  // namespace cntdem
