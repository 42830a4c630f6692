#pragma once
// The measurements behind stability cases 1-5 (bond formulations and
// integrators), parameterised by size and length: tests/test_stability.cpp
// runs short versions and asserts the criteria, perf/stability/
// bond_integrator_cases.cpp runs the long ones and writes the result tables.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "paper_scene.hpp"
#include "analysis/ring_analysis.hpp"
#include "bond_forces.hpp"
#include "bond_forces_total.hpp"
#include "dynamics_fixtures.hpp"

namespace cntdem::testing {

inline double norm3(const double* a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

template <class V>
void set_host(const V& view, const std::vector<double>& values, int comps) {
  auto h = Kokkos::create_mirror_view(view);
  for (std::size_t i = 0; i < view.extent(0); ++i)
    for (int c = 0; c < comps; ++c) h(i, c) = values[comps * i + c];
  Kokkos::deep_copy(view, h);
}

inline double max_quaternion_norm_error(const HostState& s) {
  double e = 0;
  for (std::size_t i = 0; i < s.q.size() / 4; ++i) {
    const double* q = &s.q[4 * i];
    e = std::max(e, std::fabs(std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) - 1.0));
  }
  return e;
}

inline bool all_finite(const HostState& s) {
  for (const auto* v : {&s.x, &s.v, &s.q, &s.omega, &s.force, &s.torque})
    for (double a : *v)
      if (!std::isfinite(a)) return false;
  return true;
}

// --- 1. Conservation ------------------------------------------------------------

struct MomentumDrift {
  double momentum = 0, angular_momentum = 0;  // largest |P - P0|/|P0|, |L - L0|/|L0| seen
};

// A free tube with random velocities and spins on top of a drift and a spin
// of the whole tube (every bond mode loaded, nonzero total P and L), undamped.
template <class E>
MomentumDrift momentum_drift(const std::string& formulation, const std::string& integrator, int elements, long steps,
                             long sample_every) {
  const Scene sc = free_tube_scene(elements, formulation, "integrator = \"" + integrator + "\"", steps + 1);
  HostSystem h = build_system(sc);
  std::mt19937 rng(17);
  std::normal_distribution<double> nd(0, 1);
  double origin[3] = {0, 0, 0};
  for (int i = 0; i < h.n; ++i)
    for (int c = 0; c < 3; ++c) origin[c] += h.x[3 * i + c] / h.n;
  for (int i = 0; i < h.n; ++i) {
    const double rx = h.x[3 * i] - origin[0];
    for (int c = 0; c < 3; ++c) {
      h.v[3 * i + c] = 2.0 * nd(rng) + (c == 0 ? 1.0 : 0.0);
      h.omega[3 * i + c] = 0.05 * nd(rng);
    }
    h.v[3 * i + 1] += 0.02 * rx;  // rigid spin about z, 0.02 rad/ps
    h.omega[3 * i + 2] += 0.02;
  }
  Simulation<E> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  sim.compute_forces();
  const Momenta m0 = momenta(h, sim.download(), origin);
  const double P0 = norm3(m0.P), L0 = norm3(m0.L);
  MomentumDrift out;
  for (long k = 1; k <= steps; ++k) {
    sim.step();
    if (k % sample_every && k != steps) continue;
    sim.compute_forces();
    if (k % 10000 == 0 || k == steps) sim.check_health();
    const Momenta m = momenta(h, sim.download(), origin);
    const double dP[3] = {m.P[0] - m0.P[0], m.P[1] - m0.P[1], m.P[2] - m0.P[2]};
    const double dL[3] = {m.L[0] - m0.L[0], m.L[1] - m0.L[1], m.L[2] - m0.L[2]};
    out.momentum = std::max(out.momentum, norm3(dP) / P0);
    out.angular_momentum = std::max(out.angular_momentum, norm3(dL) / L0);
  }
  return out;
}

struct LoadSums {
  double force = 0, torque = 0;  // |sum F| / max|F|, |sum (x x F + T)| / max|x x F + T|
  double vdw_energy = 0;
};

// Three tubes (bonds and vdW: a parallel and a crossing pair) after `steps`
// undamped steps from random velocities.
template <class E>
LoadSums load_sums(const std::string& formulation, long steps) {
  const std::string text =
      std::string(
          "[scene]\nname = \"sums\"\neffects = [\"bonds\", \"vdw\"]\n"
          "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 12\n"
          "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"1.3 A\", \"24.5 A\", \"0 A\"]\n"
          "[[tube]]\nname = \"c\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"0.7 A\", \"12 A\", \"23.6 "
          "A\"]\n"
          "direction = [0.766, 0.643, 0.0]\n[bonds]\nformulation = \"") +
      formulation + "\"\n[[stage]]\nsteps = " + std::to_string(steps + 1) + "\n";
  const Scene sc = parse_paper_scene(text, "sums.toml");
  HostSystem h = build_system(sc);
  std::mt19937 rng(3);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 3.0 * nd(rng);
  for (auto& w : h.omega) w = 0.03 * nd(rng);
  Simulation<E> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  for (long k = 0; k < steps; ++k) sim.step();
  sim.compute_forces();
  LoadSums out;
  out.vdw_energy = sim.thermo().energy("vdw");
  const HostState s = sim.download();
  double F[3] = {0, 0, 0}, M[3] = {0, 0, 0}, fmax = 0, mmax = 0;
  for (int i = 0; i < h.n; ++i) {
    const double* x = &s.x[3 * i];
    const double* fi = &s.force[3 * i];
    const double* ti = &s.torque[3 * i];
    const double m[3] = {x[1] * fi[2] - x[2] * fi[1] + ti[0], x[2] * fi[0] - x[0] * fi[2] + ti[1],
                         x[0] * fi[1] - x[1] * fi[0] + ti[2]};
    for (int c = 0; c < 3; ++c) {
      F[c] += fi[c];
      M[c] += m[c];
    }
    fmax = std::max(fmax, norm3(fi));
    mmax = std::max(mmax, norm3(m));
  }
  out.force = norm3(F) / fmax;
  out.torque = norm3(M) / mmax;
  return out;
}

// --- 2. Energy --------------------------------------------------------------------

struct EnergyRun {
  double fluctuation = 0;  // max - min of the total energy over the run, eV
  double drift = 0;        // fitted linear change over the run, eV
  double mean = 0;
  double first = 0, last = 0;
};

// A free 20-element tube set bending (bends by ~30 degrees; tube 96 A long),
// undamped, for `duration` ps; total energy (kinetic at full steps) every
// `sample_every` steps.
// precision: [precision] forces (stability case 11).
template <class E>
EnergyRun bending_energy(const std::string& formulation, const std::string& integrator, double dt_fs, double duration,
                         long sample_every = 1, const std::string& precision = "double") {
  char lines[192];
  std::snprintf(lines, sizeof lines, "dt = \"%.17g fs\"\nintegrator = \"%s\"\n[precision]\nforces = \"%s\"", dt_fs,
                integrator.c_str(), precision.c_str());
  const Scene sc = free_tube_scene(20, formulation, lines, 10000000000L);
  HostSystem h = build_system(sc);
  set_bending_velocity(h, 60.0);
  Simulation<E> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  const long steps = std::lround(duration / sim.dt());
  std::vector<double> e, t;
  for (long k = 0; k <= steps; ++k) {
    if (k % sample_every == 0 || k == steps) {
      sim.compute_forces();
      e.push_back(full_step_energy(sim));
      t.push_back(static_cast<double>(k) / steps);
      if (k % 100000 == 0) sim.check_health();
    }
    if (k < steps) sim.step();
  }
  EnergyRun r;
  double lo = e[0], hi = e[0], st = 0, se = 0, stt = 0, ste = 0;
  for (std::size_t k = 0; k < e.size(); ++k) {
    lo = std::min(lo, e[k]);
    hi = std::max(hi, e[k]);
    st += t[k];
    se += e[k];
    stt += t[k] * t[k];
    ste += t[k] * e[k];
  }
  const double n = static_cast<double>(e.size());
  r.fluctuation = hi - lo;
  r.drift = (n * ste - st * se) / (n * stt - st * st);  // slope per run duration
  r.mean = se / n;
  r.first = e.front();
  r.last = e.back();
  return r;
}

// --- 3. Objectivity -----------------------------------------------------------------

struct ObjectivityResult {
  double force = 0, moment = 0;  // largest change of |F| and |M| over the turn, relative to the largest initial load
};

// A 6-element chain prestressed (stretched, bent, sheared and twisted), then
// turned rigidly through 360 degrees about a tilted axis in `steps` equal
// steps. Positions and orientations are set exactly on the rotated
// configuration each step; velocities are the chord over the step and the
// exact spin, as the leapfrog drift that would produce them. The incremental
// law reaches the prestress through 400 small increments.
template <class E, class Forces>
ObjectivityResult turn_chain(int steps) {
  constexpr bool incremental = std::is_same_v<Forces, BondForces<E>>;
  const Scene sc = parse_paper_scene(straight_tube_toml(6, "\"bonds\"", "[[stage]]\nsteps = 1\n"), "chain");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  const SystemState<E> s = sim.state();
  Forces bonds(s);  // formed at the straight state
  const double dt = sim.dt();
  std::vector<double> x1 = h.x, q1 = h.q;
  for (int i = 0; i < h.n; ++i) {
    const double u = i - 2.5;
    x1[3 * i + 0] += 0.05 * u;      // stretch
    x1[3 * i + 1] += 0.04 * u * u;  // bend in y
    x1[3 * i + 2] += 0.02 * u;      // shear in z
    const Quat<double> qi{h.q[4 * i], h.q[4 * i + 1], h.q[4 * i + 2], h.q[4 * i + 3]};
    const Quat<double> qn = normalized(quat_from_rotation_vector(Vec3<double>{0.02 * u, 0.0, 0.015 * u}) * qi);
    q1[4 * i] = qn.w;
    q1[4 * i + 1] = qn.x;
    q1[4 * i + 2] = qn.y;
    q1[4 * i + 3] = qn.z;
  }
  std::vector<double> xprev = h.x, qprev = h.q;
  auto move_to = [&](const std::vector<double>& x, const std::vector<double>& q) {
    std::vector<double> v(3 * h.n), w(3 * h.n);
    for (int i = 0; i < h.n; ++i) {
      for (int c = 0; c < 3; ++c) v[3 * i + c] = (x[3 * i + c] - xprev[3 * i + c]) / dt;
      const Quat<double> a{q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]};
      const Quat<double> b{qprev[4 * i], qprev[4 * i + 1], qprev[4 * i + 2], qprev[4 * i + 3]};
      const Vec3<double> r = rotation_vector(a * conj(b));
      w[3 * i] = r.x / dt;
      w[3 * i + 1] = r.y / dt;
      w[3 * i + 2] = r.z / dt;
    }
    set_host(s.x, x, 3);
    set_host(s.q, q, 4);
    set_host(s.v, v, 3);
    set_host(s.omega, w, 3);
    xprev = x;
    qprev = q;
    if constexpr (incremental)
      bonds.compute(s, dt);
    else
      bonds.compute(s);
  };
  auto magnitudes = [&](std::vector<double>& fm, std::vector<double>& mm) {
    auto f = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), bonds.force_on_j());
    auto m = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), bonds.moment_on_j());
    fm.resize(f.extent(0));
    mm.resize(f.extent(0));
    for (std::size_t b = 0; b < f.extent(0); ++b) {
      fm[b] = std::sqrt(f(b, 0) * f(b, 0) + f(b, 1) * f(b, 1) + f(b, 2) * f(b, 2));
      mm[b] = std::sqrt(m(b, 0) * m(b, 0) + m(b, 1) * m(b, 1) + m(b, 2) * m(b, 2));
    }
  };
  const int ramp = incremental ? 400 : 1;
  for (int k = 1; k <= ramp; ++k) {
    const double t = static_cast<double>(k) / ramp;
    std::vector<double> x(3 * h.n), q(4 * h.n);
    for (int i = 0; i < h.n; ++i) {
      for (int c = 0; c < 3; ++c) x[3 * i + c] = h.x[3 * i + c] + t * (x1[3 * i + c] - h.x[3 * i + c]);
      const Quat<double> a{h.q[4 * i], h.q[4 * i + 1], h.q[4 * i + 2], h.q[4 * i + 3]};
      const Quat<double> b{q1[4 * i], q1[4 * i + 1], q1[4 * i + 2], q1[4 * i + 3]};
      const Quat<double> qn = normalized(quat_from_rotation_vector(rotation_vector(b * conj(a)) * t) * a);
      q[4 * i] = qn.w;
      q[4 * i + 1] = qn.x;
      q[4 * i + 2] = qn.y;
      q[4 * i + 3] = qn.z;
    }
    move_to(x, q);
  }
  std::vector<double> f0, m0, f, m;
  magnitudes(f0, m0);
  double fscale = 0, mscale = 0;
  for (std::size_t b = 0; b < f0.size(); ++b) {
    fscale = std::max(fscale, f0[b]);
    mscale = std::max(mscale, m0[b]);
  }
  Vec3<double> axis{0.3, 0.5, 0.81};
  axis = axis * (1.0 / norm(axis));
  const Vec3<double> centre{7.0, -3.0, 2.0};
  ObjectivityResult res;
  for (int k = 1; k <= steps; ++k) {
    const Quat<double> R = quat_from_rotation_vector(axis * (2 * M_PI * k / steps));
    std::vector<double> x(3 * h.n), q(4 * h.n);
    for (int i = 0; i < h.n; ++i) {
      const Vec3<double> p = centre + rotate(R, Vec3<double>{x1[3 * i], x1[3 * i + 1], x1[3 * i + 2]} - centre);
      x[3 * i] = p.x;
      x[3 * i + 1] = p.y;
      x[3 * i + 2] = p.z;
      const Quat<double> qn = normalized(R * Quat<double>{q1[4 * i], q1[4 * i + 1], q1[4 * i + 2], q1[4 * i + 3]});
      q[4 * i] = qn.w;
      q[4 * i + 1] = qn.x;
      q[4 * i + 2] = qn.y;
      q[4 * i + 3] = qn.z;
    }
    move_to(x, q);
    magnitudes(f, m);
    for (std::size_t b = 0; b < f.size(); ++b) {
      res.force = std::max(res.force, std::fabs(f[b] - f0[b]) / fscale);
      res.moment = std::max(res.moment, std::fabs(m[b] - m0[b]) / mscale);
    }
  }
  return res;
}

// --- 4. Large deformation -----------------------------------------------------------

struct StraighteningRun {
  double bent_angle = 0;   // relative rotation of the two ends (bond) or turning angle (tube), rad
  double bent_energy = 0;  // bond energy when released, eV
  double final_angle = 0;  // the same after the release
  double final_energy = 0;
  long release_steps = 0;
  bool finite = false;
  double quaternion_error = 0;             // max | |q| - 1 | at the end
  double bent_total = 0, final_total = 0;  // total energy (kinetic at full steps) at release and at the end, eV
  long stopped_at = -1;                    // step at which the stability guard stopped the run, -1 = ran to the end
  std::string stop_message;
};

// A two-element tube: element 1 turned by `angle` of bend and `angle` of
// twist with element 0 clamped (3000 steps), then both released into local
// damping (alpha 0.7) until the residual drops below 1e-6 eV/A.
template <class E>
StraighteningRun bend_twist_bond(const std::string& formulation, double angle) {
  const double turn_steps = 3000;
  const Scene probe =
      parse_paper_scene(straight_tube_toml(2, "\"bonds\", \"local_damping\"", "[[stage]]\nsteps = 1\n"), "p");
  const double dt = choose_time_step(probe, build_system(probe));
  char spin[64];
  std::snprintf(spin, sizeof spin, "%.17g", angle / (turn_steps * dt));
  const std::string text = straight_tube_toml(2, "\"bonds\", \"local_damping\"") +
                           "[[group]]\nname = \"a\"\ntube = \"t\"\nelements = [0, 0]\n"
                           "[[group]]\nname = \"b\"\ntube = \"t\"\nelements = [1, 1]\n"
                           "[bonds]\nformulation = \"" +
                           formulation +
                           "\"\n"
                           "[[stage]]\nsteps = 3000\n"
                           "[[stage.action]]\ntype = \"fix\"\ngroup = \"a\"\n"
                           "[[stage.action]]\ntype = \"angular_velocity\"\ngroup = \"b\"\n"
                           "value = [\"" +
                           spin + " rad/ps\", \"0 rad/ps\", \"" + spin +
                           " rad/ps\"]\n"
                           "[[stage]]\nsteps = 40000\n";
  const Scene sc = parse_paper_scene(text, "bond.toml");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  auto relative_angle = [&]() {
    const HostState s = sim.download();
    const Quat<double> q0{s.q[0], s.q[1], s.q[2], s.q[3]}, q1{s.q[4], s.q[5], s.q[6], s.q[7]};
    return norm(rotation_vector(conj(q0) * q1));
  };
  StraighteningRun r;
  sim.begin_stage(sc.stages[0]);
  for (int k = 0; k < turn_steps; ++k) sim.step();
  sim.compute_forces();
  r.bent_angle = relative_angle();
  r.bent_energy = sim.thermo().energy("bond");
  sim.begin_stage(sc.stages[1]);
  for (; r.release_steps < 40000; ++r.release_steps) {
    sim.compute_forces();
    if (r.release_steps % 50 == 0) {
      sim.check_health();
      if (sim.thermo().residual() < 1e-6) break;
    }
    sim.advance();
  }
  sim.compute_forces();
  const HostState s = sim.download();
  r.final_angle = relative_angle();
  r.final_energy = sim.thermo().energy("bond");
  r.finite = all_finite(s);
  r.quaternion_error = max_quaternion_norm_error(s);
  return r;
}

// A tube bent by the bend_loop drive into a full circle (ends one tube
// diameter apart along the axis), then released: with viscous damping at
// `rate` (1/ps), or undamped when rate = 0. Angles are the tube's turning angle.
template <class E>
StraighteningRun release_circle(const std::string& formulation, int elements, long bend_steps, long release_steps,
                                double rate) {
  char damping[96] = "";
  if (rate > 0) std::snprintf(damping, sizeof damping, "[damping]\nviscous_rate = \"%.17g 1/ps\"\n", rate);
  const std::string text =
      straight_tube_toml(elements, rate > 0 ? "\"bonds\", \"viscous_damping\"" : "\"bonds\"") +
      "[bonds]\nformulation = \"" + formulation + "\"\n" + damping +
      "[[stage]]\nname = \"bend\"\nsteps = " + std::to_string(bend_steps) +
      "\n"
      "[[stage.action]]\ntype = \"bend_loop\"\ntube = \"t\"\noverlap = \"0 A\"\nlayer_gap = \"25 A\"\n"
      "[[stage]]\nname = \"release\"\nsteps = " +
      std::to_string(release_steps) + "\n";
  const Scene sc = parse_paper_scene(text, "circle.toml");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  const double spacing = h.types[0].spacing;
  StraighteningRun r;
  sim.begin_stage(sc.stages[0]);
  for (long k = 0; k < bend_steps; ++k) sim.step();
  sim.compute_forces();
  r.bent_energy = sim.thermo().energy("bond");
  r.bent_angle = analyze_ring(sim.download().x, 0, h.n, spacing, {}).turning_angle;
  sim.begin_stage(sc.stages[1]);
  sim.compute_forces();
  r.bent_total = full_step_energy(sim);
  try {
    for (long k = 0; k < release_steps; ++k) {
      sim.step();
      r.release_steps = k + 1;
      if (k % 100 == 0) sim.check_health();
    }
    sim.compute_forces();
    sim.check_health();
  } catch (const InstabilityError& e) {
    r.stopped_at = e.step();
    r.stop_message = e.what();
  }
  sim.compute_forces();
  r.final_total = full_step_energy(sim);
  const HostState s = sim.download();
  r.final_angle = analyze_ring(s.x, 0, h.n, spacing, {}).turning_angle;
  r.final_energy = sim.thermo().energy("bond");
  r.finite = all_finite(s);
  r.quaternion_error = max_quaternion_norm_error(s);
  return r;
}

// --- 5. Time step ----------------------------------------------------------------------

// Does a free 30-element tube with small random velocities survive `steps`
// undamped steps at dt = f dt_c? Unstable = the stability guard fires or the
// energy grows tenfold. With local damping alpha > 0 the critical step is the
// damped one, dt_c / sqrt(1 + alpha).
template <class E>
bool stable_at(double f, const std::string& integrator, long steps, double alpha = 0) {
  const std::string effects = alpha > 0 ? "\"bonds\", \"local_damping\"" : "\"bonds\"";
  char damping[64] = "";
  if (alpha > 0) std::snprintf(damping, sizeof damping, "[damping]\nlocal_alpha = %.17g\n", alpha);
  const Scene probe =
      parse_paper_scene(straight_tube_toml(30, effects, std::string(damping) + "[[stage]]\nsteps = 1\n"), "p");
  const double dtc = critical_time_step(build_system(probe), probe);
  char lines[160];
  std::snprintf(lines, sizeof lines, "[time]\ndt = \"%.17g fs\"\nallow_above_critical = true\nintegrator = \"%s\"\n",
                f * dtc * 1e3, integrator.c_str());
  const Scene sc = parse_paper_scene(
      straight_tube_toml(30, effects,
                         std::string(damping) + lines + "[[stage]]\nsteps = " + std::to_string(steps + 1) + "\n"),
      "dt.toml");
  HostSystem h = build_system(sc);
  std::mt19937 rng(5);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 0.3 * nd(rng);
  for (auto& w : h.omega) w = 0.003 * nd(rng);
  Simulation<E> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  sim.compute_forces();
  const double e0 = full_step_energy(sim);
  try {
    for (long k = 0; k < steps; ++k) {
      sim.step();
      if (k % 100 == 0) sim.check_health();
    }
    sim.compute_forces();
    sim.check_health();
  } catch (const InstabilityError&) {
    return false;
  }
  // damped runs lose energy: compare with the start either way
  return full_step_energy(sim) < 10 * e0;
}

// Bisection of the stable/unstable boundary in dt / dt_c over [0.5, 2].
template <class E>
double instability_threshold(const std::string& integrator, int iterations, long steps, double alpha = 0) {
  double lo = 0.5, hi = 2.0;
  if (!stable_at<E>(lo, integrator, steps, alpha) || stable_at<E>(hi, integrator, steps, alpha)) return -1;
  for (int it = 0; it < iterations; ++it) {
    const double mid = 0.5 * (lo + hi);
    (stable_at<E>(mid, integrator, steps, alpha) ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

struct GuardStop {
  long step = -1;  // step at which the guard fired (-1: it did not within the run)
  std::string message;
  bool finite_at_stop = false;
};

// A free 20-element tube run at `factor` times the critical step (allowed),
// health checked every 100 steps as in the run loop.
template <class E>
GuardStop run_above_critical(const std::string& formulation, double factor, long max_steps) {
  const Scene probe = free_tube_scene(20, formulation, "");
  const double dtc = critical_time_step(build_system(probe), probe);
  char lines[128];
  std::snprintf(lines, sizeof lines, "dt = \"%.17g fs\"\nallow_above_critical = true", factor * dtc * 1e3);
  const Scene sc = free_tube_scene(20, formulation, lines, max_steps + 1);
  HostSystem h = build_system(sc);
  std::mt19937 rng(2);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 0.3 * nd(rng);
  Simulation<E> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  GuardStop g;
  try {
    for (long k = 0; k < max_steps; ++k) {
      sim.step();
      if (k % 100 == 0) sim.check_health();
    }
  } catch (const InstabilityError& e) {
    g.step = e.step();
    g.message = e.what();
  }
  g.finite_at_stop = first_non_finite(sim.state()) == -1;
  return g;
}

}  // namespace cntdem::testing
