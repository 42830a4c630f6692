#pragma once
// Reductions for the thermo output and the health checks: kinetic energies,
// residual (unbalanced) force, momentum sums and a NaN/inf trap.
#include "system_state.hpp"
#include "units.hpp"
#include "vec3.hpp"

#include <cmath>

namespace cntdem {

struct Observables {
  double kinetic_translational = 0;  // eV
  double kinetic_rotational = 0;     // eV
  double max_residual_force = 0;     // eV/A, over free (not kinematically driven) elements
  double rms_residual_force = 0;     // eV/A
  double max_residual_torque = 0;    // eV
  int free_elements = 0;
};

// Largest squared norm of a per-element vector over free elements.
template <class ExecSpace, class V>
double max_free_norm2(const SystemState<ExecSpace>& s, const V& vec, const char* label) {
  auto mask = s.dof_mask;
  double m2 = 0;
  Kokkos::parallel_reduce(
      label, Kokkos::RangePolicy<ExecSpace>(0, s.n),
      KOKKOS_LAMBDA(const int i, double& m) {
        if (mask(i) != 0) return;
        const double a = vec(i, 0) * vec(i, 0) + vec(i, 1) * vec(i, 1) + vec(i, 2) * vec(i, 2);
        if (a > m) m = a;
      },
      Kokkos::Max<double>(m2));
  return m2;
}

template <class ExecSpace>
Observables measure(const SystemState<ExecSpace>& s) {
  auto v = s.v, w = s.omega, f = s.force, t = s.torque;
  auto mass = s.mass, inertia = s.inertia;
  auto mask = s.dof_mask;
  Observables o;
  using policy = Kokkos::RangePolicy<ExecSpace>;
  double kt = 0, kr = 0, f2 = 0;
  int nfree = 0;
  Kokkos::parallel_reduce(
      "cntdem::observe::sums", policy(0, s.n),
      KOKKOS_LAMBDA(const int i, double& a, double& b, double& c, int& nf) {
        a += 0.5 * mass(i) * (v(i, 0) * v(i, 0) + v(i, 1) * v(i, 1) + v(i, 2) * v(i, 2)) / kAccel;
        b += 0.5 * inertia(i) * (w(i, 0) * w(i, 0) + w(i, 1) * w(i, 1) + w(i, 2) * w(i, 2)) / kAccel;
        if (mask(i) == 0) {
          c += f(i, 0) * f(i, 0) + f(i, 1) * f(i, 1) + f(i, 2) * f(i, 2);
          ++nf;
        }
      },
      kt, kr, f2, nfree);
  const double fmax2 = max_free_norm2(s, s.force, "cntdem::observe::max_force");
  const double tmax2 = max_free_norm2(s, s.torque, "cntdem::observe::max_torque");
  o.kinetic_translational = kt;
  o.kinetic_rotational = kr;
  o.free_elements = nfree;
  // Kokkos::Max starts from the lowest double: no free element means no residual
  o.max_residual_force = nfree > 0 ? std::sqrt(fmax2) : 0.0;
  o.max_residual_torque = nfree > 0 ? std::sqrt(tmax2) : 0.0;
  o.rms_residual_force = nfree > 0 ? std::sqrt(f2 / nfree) : 0.0;
  return o;
}

// Smallest id of an element whose position, velocity, orientation, angular
// velocity, force or torque is not finite, or -1 when all are.
template <class ExecSpace>
int first_non_finite(const SystemState<ExecSpace>& s) {
  auto x = s.x, v = s.v, f = s.force, w = s.omega, t = s.torque;
  auto q = s.q;  // a different View type: one auto declaration deduces one type
  int bad = s.n;
  Kokkos::parallel_reduce(
      "cntdem::observe::nan_trap", Kokkos::RangePolicy<ExecSpace>(0, s.n),
      KOKKOS_LAMBDA(const int i, int& m) {
        double acc = q(i, 0) + q(i, 1) + q(i, 2) + q(i, 3);
        for (int c = 0; c < 3; ++c) acc += x(i, c) + v(i, c) + f(i, c) + w(i, c) + t(i, c);
        // acc - acc is 0 for finite values and NaN for NaN or inf
        if (!(acc - acc == 0.0) && i < m) m = i;
      },
      Kokkos::Min<int>(bad));
  return bad < s.n ? bad : -1;
}

}  // namespace cntdem
