#pragma once
// Shared set-ups for the integrator and stability tests: a free tube set
// bending (a smooth, large, nonlinear vibration), energies with kinetic
// energy at full steps for either integrator, momenta.
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "paper_scene.hpp"
#include "scene_fixtures.hpp"

namespace cntdem::testing {

// Step counts of the long dynamics tests: in full on Serial, a fifth on the
// threaded and GPU backends, where thousands of tiny kernels cost launch and
// synchronisation time rather than physics (the code is the same, and OpenMP
// reproduces Serial bit for bit: test_reference.cpp).
template <class E>
long backend_share(long n) {
#if defined(KOKKOS_ENABLE_SERIAL)
  if (std::is_same<E, Kokkos::Serial>::value) return n;
#endif
  return n / 5;
}

// A free straight tube along x with `elements` elements, bonds only, the
// given bond formulation and [time] lines, one long undamped stage.
inline Scene free_tube_scene(int elements, const std::string& formulation, const std::string& time_lines,
                             long steps = 1000000) {
  return parse_paper_scene(straight_tube_toml(elements, "\"bonds\"",
                                              "[bonds]\nformulation = \"" + formulation + "\"\n[time]\n" + time_lines +
                                                  "\n[[stage]]\nsteps = " + std::to_string(steps) + "\n"),
                           "test");
}

// Transverse velocity v0 ((s/L)^2 - 1/12) along y (zero net momentum) with the
// spin ds(v_y)/ds about z that keeps the elements turning with the bent axis:
// mostly the lowest symmetric bending mode of the free tube.
inline void set_bending_velocity(HostSystem& h, double v0) {
  double mean = 0;
  for (int i = 0; i < h.n; ++i) mean += h.x[3 * i] / h.n;
  double half = 0;
  for (int i = 0; i < h.n; ++i) half = std::max(half, std::fabs(h.x[3 * i] - mean));
  const double L = 2 * half;
  for (int i = 0; i < h.n; ++i) {
    const double s = h.x[3 * i] - mean;
    h.v[3 * i + 1] = v0 * (s * s / (L * L) - 1.0 / 12);
    h.omega[3 * i + 2] = v0 * 2 * s / (L * L);
  }
}

// Kinetic energy at the full step t from the state between force evaluation
// and update: velocity Verlet holds v(t); leapfrog holds v(t - dt/2), and
// v(t) = v(t - dt/2) + dt/2 F(t)/m.
template <class E>
double full_step_kinetic(const Simulation<E>& sim, const HostState& s) {
  const HostSystem& h = sim.host();
  const bool leapfrog = sim.scene().time.integrator == Integrator::Leapfrog;
  const double half = leapfrog ? 0.5 * sim.dt() * kAccel : 0.0;
  double k = 0;
  for (int i = 0; i < h.n; ++i)
    for (int c = 0; c < 3; ++c) {
      const double v = s.v[3 * i + c] + half * s.force[3 * i + c] / h.mass[i];
      const double w = s.omega[3 * i + c] + half * s.torque[3 * i + c] / h.inertia[i];
      k += 0.5 * (h.mass[i] * v * v + h.inertia[i] * w * w) / kAccel;
    }
  return k;
}

// Total energy (bond + vdW + kinetic at the full step) after compute_forces().
template <class E>
double full_step_energy(Simulation<E>& sim) {
  const Thermo t = sim.thermo();
  return t.potential() + full_step_kinetic(sim, sim.download());
}

// Linear and angular momentum (about `origin`, spins included) of the stored
// state. For leapfrog, x(t) x v(t - dt/2) equals x(t - dt) x v(t - dt/2): the
// discretely conserved angular momentum.
struct Momenta {
  double P[3] = {0, 0, 0}, L[3] = {0, 0, 0};
};
inline Momenta momenta(const HostSystem& h, const HostState& s, const double origin[3]) {
  Momenta m;
  for (int i = 0; i < h.n; ++i) {
    double r[3], p[3];
    for (int c = 0; c < 3; ++c) {
      r[c] = s.x[3 * i + c] - origin[c];
      p[c] = h.mass[i] * s.v[3 * i + c];
      m.P[c] += p[c];
    }
    m.L[0] += r[1] * p[2] - r[2] * p[1] + h.inertia[i] * s.omega[3 * i + 0];
    m.L[1] += r[2] * p[0] - r[0] * p[2] + h.inertia[i] * s.omega[3 * i + 1];
    m.L[2] += r[0] * p[1] - r[1] * p[0] + h.inertia[i] * s.omega[3 * i + 2];
  }
  return m;
}

}  // namespace cntdem::testing
