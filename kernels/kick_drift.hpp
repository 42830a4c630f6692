#pragma once
// The two halves every integrator here is made of, per element:
//   kick:  v += h F/m, omega += h T/I on the free degrees of freedom (damped
//          with the velocities at hand when kDamped);
//   drift: x += dt v, and the orientation turned by the exact rotation of
//          omega dt, then renormalised.
// Leapfrog is kick(dt) + drift(dt), velocity Verlet kick(dt/2) + drift(dt)
// then kick(dt/2) after the next forces, FIRE its own steering + drift(dt);
// the stability guard's check sits between kick and drift in each.
#include "damping.hpp"
#include "system_state.hpp"
#include "units.hpp"
#include "vec3.hpp"

namespace cntdem {

template <class ExecSpace, bool kDamped>
KOKKOS_FORCEINLINE_FUNCTION void kick(const int i, const double h, const SystemState<ExecSpace>& s, const Damping& d) {
  const int m = s.dof_mask(i);
  const double am = h * kAccel / s.mass(i), ai = h * kAccel / s.inertia(i);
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

// (forced inline, like kick: GCC otherwise calls drift per element)
template <class ExecSpace>
KOKKOS_FORCEINLINE_FUNCTION void drift(const int i, const double dt, const SystemState<ExecSpace>& s) {
  for (int c = 0; c < 3; ++c) s.x(i, c) += dt * s.v(i, c);
  const Quat<double> dq = quat_from_rotation_vector(Vec3<double>{s.omega(i, 0), s.omega(i, 1), s.omega(i, 2)} * dt);
  const Quat<double> qn = normalized(dq * Quat<double>{s.q(i, 0), s.q(i, 1), s.q(i, 2), s.q(i, 3)});
  s.q(i, 0) = qn.w;
  s.q(i, 1) = qn.x;
  s.q(i, 2) = qn.y;
  s.q(i, 3) = qn.z;
}

}  // namespace cntdem
