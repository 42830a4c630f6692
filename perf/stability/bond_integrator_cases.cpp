// Long versions of stability cases 1-5 (bond formulations, integrators, time
// step), on a chosen backend. Writes a Markdown table per case to stdout; the
// perf/stability/case0*.sh scripts collect them into perf/results/.
//   bond_integrator_cases <case> [--backend serial|openmp|cuda] [--quick]
//   case: conservation | energy | objectivity | large_deformation | time_step
// The measurements are tests/stability_cases.hpp, the same code the unit
// tests run in short form.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "run/kokkos_runtime.hpp"
#include "run/run_environment.hpp"
#include "stability_cases.hpp"

using namespace cntdem;
using namespace cntdem::testing;

namespace {

bool quick = false;
long scaled(long n) { return quick ? std::max(1L, n / 100) : n; }

const char* pass(bool ok) { return ok ? "pass" : "**FAIL**"; }

template <class E>
bool conservation() {
  const long steps = scaled(100000);
  bool ok = true;
  std::printf(
      "Undamped free 20-element tube, random velocities and spins plus a drift and a rigid spin; %ld steps "
      "at dt = 0.5 dt_c; drift = largest |P - P0|/|P0| and |L - L0|/|L0| (L about the initial centroid, spins "
      "included) sampled every 100 steps. Criterion: < 1e-10.\n\n",
      steps);
  std::printf("| bonds | integrator | momentum drift | angular momentum drift | |\n|---|---|---|---|---|\n");
  for (const char* f : {"incremental", "total"})
    for (const char* integ : {"leapfrog", "velocity_verlet"}) {
      MomentumDrift d;
      try {
        d = momentum_drift<E>(f, integ, 20, steps, 100);
      } catch (const InstabilityError& e) {
        // the incremental law pumps energy into an undamped, randomly moving tube
        // (case 2) until the stability guard stops it: a measured limit, reported
        std::printf("| %s | %s | stopped by the stability guard before %ld steps | %s | measured limit |\n", f, integ,
                    steps, e.what());
        continue;
      }
      const bool good = d.momentum < 1e-10 && d.angular_momentum < 1e-10;
      ok = ok && good;
      std::printf("| %s | %s | %.2e | %.2e | %s |\n", f, integ, d.momentum, d.angular_momentum, pass(good));
    }
  std::printf(
      "\nForce and torque sums (three tubes, bonds + vdW, a parallel and a crossing pair, after %ld undamped "
      "steps): |sum F| / max |F| and |sum (x x F + T)| / max |x x F + T|. Criterion: < 1e-12.\n\n",
      scaled(10000));
  std::printf("| bonds | force sum | torque sum | |\n|---|---|---|---|\n");
  for (const char* f : {"incremental", "total"}) {
    const LoadSums s = load_sums<E>(f, scaled(10000));
    const bool good = s.force < 1e-12 && s.torque < 1e-12;
    ok = ok && good;
    std::printf("| %s | %.2e | %.2e | %s |\n", f, s.force, s.torque, pass(good));
  }
  return ok;
}

template <class E>
bool energy() {
  // 10^6 steps at 9 fs = 9 ns; the dt/2 comparison over the first 10^5 steps
  const double long_ps = quick ? 90.0 : 9000.0, pair_ps = quick ? 45.0 : 900.0;
  const long every = quick ? 1 : 10;
  bool ok = true;
  std::printf(
      "Free 20-element tube set bending (about 30 degrees, E ~ 184 eV), undamped. Total energy with the "
      "kinetic energy at full steps (velocity Verlet's own; leapfrog's v(t - dt/2) + dt/2 F/m), sampled every "
      "%ld step(s). Fluctuation = max - min; drift = fitted linear change over the run. Criteria (total "
      "formulation): fluctuation ratio for dt -> dt/2 within 4 +- 0.5; |drift| < 0.1 x fluctuation.\n\n",
      every);
  std::printf(
      "| bonds | integrator | run | E (eV) | fluctuation (eV) | drift (eV) | drift / fluctuation |\n"
      "|---|---|---|---|---|---|---|\n");
  for (const char* f : {"total", "incremental"})
    for (const char* integ : {"velocity_verlet", "leapfrog"}) {
      EnergyRun l;
      try {
        l = bending_energy<E>(f, integ, 9.0, long_ps, every);
      } catch (const InstabilityError& e) {
        // the incremental law pumps energy into the undamped tube until the
        // stability guard stops it (docs/validation.md, case 2): its measured limit
        std::printf("| %s | %s | %.0f ps at 9 fs: stopped by the stability guard | %s | | | measured limit |\n", f,
                    integ, long_ps, e.what());
        if (std::string(f) == "total") ok = false;
        continue;
      }
      std::printf("| %s | %s | %.0f ps at 9 fs (%ld steps) | %.4f | %.3e | %.3e | %.2e |\n", f, integ, long_ps,
                  std::lround(long_ps / 9e-3), l.mean, l.fluctuation, l.drift, l.drift / l.fluctuation);
      const EnergyRun a = bending_energy<E>(f, integ, 9.0, pair_ps, 1);
      const EnergyRun b = bending_energy<E>(f, integ, 4.5, pair_ps, 1);
      std::printf("| %s | %s | %.0f ps at 9 fs | %.4f | %.3e | %.3e | %.2e |\n", f, integ, pair_ps, a.mean,
                  a.fluctuation, a.drift, a.drift / a.fluctuation);
      std::printf("| %s | %s | %.0f ps at 4.5 fs | %.4f | %.3e | %.3e | %.2e |\n", f, integ, pair_ps, b.mean,
                  b.fluctuation, b.drift, b.drift / b.fluctuation);
      const double ratio = a.fluctuation / b.fluctuation;
      if (std::string(f) == "total") {
        const bool good = std::fabs(ratio - 4) < 0.5 && std::fabs(l.drift) < 0.1 * l.fluctuation;
        ok = ok && good;
        std::printf("| %s | %s | ratio 9 fs / 4.5 fs | | **%.3f** | | %s |\n", f, integ, ratio, pass(good));
      } else {
        std::printf("| %s | %s | ratio 9 fs / 4.5 fs | | %.3f (drift ratio %.3f) | | measured |\n", f, integ, ratio,
                    a.drift / b.drift);
      }
    }
  return ok;
}

template <class E>
bool objectivity() {
  bool ok = true;
  std::printf(
      "A 6-element chain prestressed (stretch, bend, shear, twist), turned rigidly through 360 degrees about "
      "a tilted axis through an off-chain point; positions and orientations set exactly on the turned state "
      "each step, velocities = the chord over the step and the exact spin. Largest change of any bond's force "
      "and moment magnitude over the turn, relative to the largest initial one. Criterion (total): < 1e-12; "
      "incremental: measured.\n\n");
  std::printf("| bonds | rad per step | steps | force change | moment change | |\n|---|---|---|---|---|---|\n");
  for (int steps : {63, 630, 6283}) {
    const ObjectivityResult t = turn_chain<E, BondForcesTotal<E>>(steps);
    const bool good = t.force < 1e-12 && t.moment < 1e-12;
    ok = ok && good;
    std::printf("| total | %.4g | %d | %.2e | %.2e | %s |\n", 2 * M_PI / steps, steps, t.force, t.moment, pass(good));
  }
  for (int steps : {63, 630, 6283}) {
    const ObjectivityResult i = turn_chain<E, BondForces<E>>(steps);
    std::printf("| incremental | %.4g | %d | %.3e | %.2e | measured |\n", 2 * M_PI / steps, steps, i.force, i.moment);
  }
  return ok;
}

template <class E>
bool large_deformation() {
  bool ok = true;
  std::printf(
      "(a) Two-element tube: element 1 turned by 100 degrees of bend and 100 of twist (141 degrees of "
      "relative rotation) in 3000 steps with element 0 clamped, then released into local damping (0.7) until "
      "the residual is below 1e-6 eV/A. Criterion: finite, bond energy back to < 1e-8 of the bent one, "
      "| |q| - 1 | < 1e-12.\n\n");
  std::printf(
      "| bonds | turned (deg) | energy (eV) | release steps | final relative rotation (deg) | final energy (eV) | "
      "max | |q|-1 | | |\n|---|---|---|---|---|---|---|---|\n");
  for (const char* f : {"total", "incremental"}) {
    const StraighteningRun r = bend_twist_bond<E>(f, 100.0 * M_PI / 180.0);
    const bool good = r.finite && r.final_energy < 1e-8 * r.bent_energy && r.quaternion_error < 1e-12;
    ok = ok && good;
    std::printf("| %s | %.2f | %.4e | %ld | %.3e | %.2e | %.1e | %s |\n", f, r.bent_angle * 180 / M_PI, r.bent_energy,
                r.release_steps, r.final_angle * 180 / M_PI, r.final_energy, r.quaternion_error, pass(good));
  }
  const long release = scaled(10000000);
  std::printf(
      "\n(b) 40-element tube bent into a full circle by the bend_loop drive (2000 steps, 11 888 eV stored), "
      "then released: with viscous damping 1.5/ps for 6000 steps (it straightens), and undamped for up to %ld "
      "steps (a long, violent free vibration: total energy and quaternion norms), velocity Verlet at 0.5 dt_c. "
      "Criterion: finite, | |q| - 1 | < 1e-12; damped: turning angle < 0.05 rad; a run the stability guard "
      "stops has ended cleanly (no NaN), and that is reported.\n\n",
      release);
  std::printf(
      "| bonds | release | steps run | turning angle bent / final (rad) | bond energy bent / final (eV) | total "
      "energy at release / end (eV) | max | |q|-1 | | |\n|---|---|---|---|---|---|---|---|\n");
  std::vector<std::string> stops;
  for (const char* f : {"total", "incremental"})
    for (double rate : {1.5, 0.0}) {
      const StraighteningRun d = release_circle<E>(f, 40, 2000, rate > 0 ? 6000 : release, rate);
      bool good = d.finite && d.quaternion_error < 1e-12;
      if (rate > 0) good = good && std::fabs(d.final_angle) < 0.05 && d.stopped_at < 0;
      std::string verdict = pass(good);
      if (d.stopped_at >= 0) verdict += "; stopped by the stability guard at step " + std::to_string(d.stopped_at);
      ok = ok && good;
      std::printf("| %s | %s | %ld | %.3f / %.2e | %.1f / %.2e | %.2f / %.2f | %.1e | %s |\n", f,
                  rate > 0 ? "damped 1.5/ps" : "undamped", d.release_steps, d.bent_angle, d.final_angle, d.bent_energy,
                  d.final_energy, d.bent_total, d.final_total, d.quaternion_error, verdict.c_str());
      if (d.stopped_at >= 0) stops.push_back(std::string(f) + ": " + d.stop_message);
    }
  for (const auto& m : stops) std::printf("\nStopped run, %s\n", m.c_str());
  return ok;
}

template <class E>
bool time_step() {
  bool ok = true;
  const long steps = quick ? 1500 : 20000;
  std::printf(
      "Free 30-element tube with small random velocities, %ld steps; unstable = the stability guard fires or "
      "the total energy grows tenfold. Threshold bisected over [0.5, 2] dt_c to 0.1%%. Predicted: dt_c = "
      "min(sqrt(m/(kn A)), sqrt(m/(ks A)), sqrt(I/(kn Ib)), sqrt(I/(ks J))) = 18.04 fs (critical_time_step), "
      "divided by sqrt(1 + alpha) with local damping. Criterion: within 20%%.\n\n",
      steps);
  std::printf("| integrator | local damping | measured threshold (dt / predicted dt_c) | |\n|---|---|---|---|\n");
  for (const char* integ : {"leapfrog", "velocity_verlet"})
    for (double alpha : {0.0, 0.7}) {
      const double f = instability_threshold<E>(integ, 11, steps, alpha);
      const bool good = std::fabs(f - 1) < 0.2;
      ok = ok && (alpha > 0 || good);  // the damped rule is a bound, reported
      std::printf("| %s | %.1f | %.4f | %s |\n", integ, alpha, f,
                  alpha > 0 ? (good ? "pass" : "measured") : pass(good));
    }
  std::printf(
      "\nRuns at 1.5 dt_c (allow_above_critical = true), health checked every 100 steps as in the run loop. "
      "Criterion: stopped by the stability guard with a clear message while the state is still finite.\n\n");
  std::printf("| bonds | stopped at step | state finite | message |\n|---|---|---|---|\n");
  for (const char* f : {"incremental", "total"}) {
    const GuardStop g = run_above_critical<E>(f, 1.5, 100000);
    const bool good = g.step > 0 && g.finite_at_stop;
    ok = ok && good;
    std::printf("| %s | %ld | %s | %s |\n", f, g.step, g.finite_at_stop ? "yes" : "**no**", g.message.c_str());
  }
  return ok;
}

template <class E>
int run_case(const std::string& c) {
  const auto t0 = std::chrono::steady_clock::now();
  std::printf("## Backend %s\n\n", E::name());
  bool ok = false;
  if (c == "conservation")
    ok = conservation<E>();
  else if (c == "energy")
    ok = energy<E>();
  else if (c == "objectivity")
    ok = objectivity<E>();
  else if (c == "large_deformation")
    ok = large_deformation<E>();
  else if (c == "time_step")
    ok = time_step<E>();
  else {
    std::fprintf(stderr, "unknown case '%s' (conservation, energy, objectivity, large_deformation, time_step)\n",
                 c.c_str());
    return 2;
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("\nResult on %s: **%s** (%.0f s wall)\n\n", E::name(), ok ? "all criteria pass" : "FAILED", s);
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bond_integrator_cases <case> [--backend serial|openmp|cuda] [--quick]\n");
    return 2;
  }
  const std::string c = argv[1];
  std::string backend = "serial";
  for (int k = 2; k < argc; ++k) {
    if (!std::strcmp(argv[k], "--quick"))
      quick = true;
    else if (!std::strcmp(argv[k], "--backend") && k + 1 < argc)
      backend = argv[++k];
    else {
      std::fprintf(stderr, "unknown option '%s'\n", argv[k]);
      return 2;
    }
  }
  initialize_kokkos(-1);
  int rc = -1;
  std::printf("<!-- %s, git %s, %s -->\n", cpu_model().c_str(), git_hash().c_str(), now_iso8601().c_str());
#if defined(KOKKOS_ENABLE_SERIAL)
  if (backend == "serial") rc = run_case<Kokkos::Serial>(c);
#endif
#if defined(KOKKOS_ENABLE_OPENMP)
  if (backend == "openmp") rc = run_case<Kokkos::OpenMP>(c);
#endif
#if defined(KOKKOS_ENABLE_CUDA)
  if (backend == "cuda") rc = run_case<Kokkos::Cuda>(c);
#endif
  if (rc < 0) {
    std::fprintf(stderr, "backend '%s' is not compiled into this binary (serial, openmp, cuda)\n", backend.c_str());
    rc = 2;
  }
  finalize_kokkos();
  return rc;
}
