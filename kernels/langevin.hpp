#pragma once
// Langevin thermostat, translational and rotational, as the exact
// Ornstein-Uhlenbeck step of the velocities, v <- c v + sqrt((1 - c^2) kT/m) xi
// with c = exp(-dt/tau), delivered as a force the leapfrog kick turns into
// exactly that change: F = m [(c - 1) v + sqrt((1 - c^2) kT/m) xi] / dt. With
// leapfrog (kick, drift) each step is then O-B-A: the OU step on v(t - dt/2),
// the kick by the other forces, the drift. A free element's velocity variance
// is kT/m for any dt (fluctuation-dissipation exact for the OU part); with
// forces the error is that of the splitting, measured in tests/test_thermostat.cpp
// and the accuracy study. The same for omega with the inertia I.
//
// Noise: kernels/counter_rng.hpp, keyed by (seed, element, step, component
// 0..5), so the forces are the same on every backend and thread count and a
// restart continues them. Held degrees of freedom get nothing (the kick
// skips them, and their reaction forces stay the loads').
#include "counter_rng.hpp"
#include "dof_bits.hpp"
#include "system_state.hpp"
#include "units.hpp"

#include <cmath>

namespace cntdem {

struct LangevinParams {
  double dt = 0;       // ps, the step the kick uses
  double kT = 0;       // eV
  double c_trans = 1;  // exp(-dt/tau)
  double c_rot = 1;    // 1: rotations not thermostatted
  std::uint64_t seed = 1;
  long step = 0;
};

// Adds the thermostat's force and torque to every element.
template <class ExecSpace>
void apply_langevin(const SystemState<ExecSpace>& s, const LangevinParams p) {
  auto v = s.v, w = s.omega, f = s.force, t = s.torque;
  auto mass = s.mass, inertia = s.inertia;
  auto mask = s.dof_mask;
  const double to_force = 1.0 / (kAccel * p.dt);  // m dv / (kAccel dt) is a force in eV/A
  const double gt = p.c_trans - 1, gr = p.c_rot - 1;
  const double st = p.kT * kAccel * (1 - p.c_trans * p.c_trans), sr = p.kT * kAccel * (1 - p.c_rot * p.c_rot);
  const bool rotations = p.c_rot != 1;
  Kokkos::parallel_for(
      "cntdem::thermostat::langevin", Kokkos::RangePolicy<ExecSpace>(0, s.n), KOKKOS_LAMBDA(const int i) {
        const int m = mask(i);
        const std::uint64_t id = static_cast<std::uint64_t>(i), step = static_cast<std::uint64_t>(p.step);
        const double mi = mass(i), sigma_v = std::sqrt(st / mi);
        for (int c = 0; c < 3; ++c)
          if (!(m & (1 << c)))
            f(i, c) += mi * to_force * (gt * v(i, c) + sigma_v * unit_noise(counter_hash(p.seed, id, step, c)));
        if (!rotations) return;
        const double Ii = inertia(i), sigma_w = std::sqrt(sr / Ii);
        for (int c = 0; c < 3; ++c)
          if (!(m & (8 << c)))
            t(i, c) += Ii * to_force * (gr * w(i, c) + sigma_w * unit_noise(counter_hash(p.seed, id, step, 3 + c)));
      });
}

}  // namespace cntdem
