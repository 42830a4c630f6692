#pragma once
// Where [precision] forces = "mixed" is meaningless, and refused before a run starts.
//
// The float laws (kernels/force_precision.hpp) give every load within gamma = 1.4e-6
// of the partial terms it is made of (FloatLawBudget). Two uses of a run cannot
// survive that:
//
// 1. A relaxation stop tolerance (until_max_force, in a dynamics or FIRE stage) below
//    the float resolution of the residual. At a relaxed state the residual of an
//    element is a near-cancelling sum of loads that do not vanish: the vdW pair forces
//    of a contact (each pair's repulsive and attractive parts, at the well
//    S_vdw = 4 eps' (9.5 A D0^-10.5 + 3.5 B D0^-4.5) / r per pair, about two pairs per
//    contact) and the bond loads that carry the scene's applied loads (a total force F
//    gives bond forces up to F and moments up to M + F l over the tube length l; the
//    bend-loop drive a moment kn Ib kappa T). As a force at the element radius R, a
//    bond moment M_b and the law's d x f terms count (M_b + 1.5 T F_b) / R; each
//    element has two bonds. The residual is then known only to
//        floor = gamma * max(2 S_vdw, 2 F_b, 2 (M_b + 1.5 T F_b) / R),
//    and a tolerance below it could be met or missed by rounding alone. Loads the
//    scene does not state (prescribed velocities' strains) are not counted: the floor
//    is then a lower bound.
// 2. An undamped dynamics stage whose time step makes the integrator's energy error
//    smaller than the float error. Leapfrog and velocity Verlet exchange energy with a
//    mode of frequency w at relative amplitude (w dt)^2 / 4; the stiffest bond mode has
//    w = 2 / dt_c, so (dt / dt_c)^2. Below dt / dt_c = sqrt(gamma) = 1.2e-3 every mode
//    is integrated more accurately than its forces are evaluated: the step buys
//    nothing but cost, and the energy record shows float rounding, not the integrator.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "system/host_system.hpp"
#include "force_precision.hpp"
#include "scene/scene.hpp"

namespace cntdem {

// The float resolution of the residual force (eV/A) in stage k of a mixed-precision run.
inline double mixed_residual_floor(const Scene& sc, const HostSystem& h, std::size_t k) {
  const double gamma = FloatLawBudget::law_relative_error;
  double floor = 0;
  for (const TubeParams& p : h.types) {
    const double T = p.spacing, R = p.radius;
    if (sc.has("vdw")) {
      const double D = p.D0;
      const double s_vdw =
          4 * p.eps_prime * (9.5 * p.A * std::pow(D, -10.5) + 3.5 * p.B * std::pow(D, -4.5)) / p.tube_radius;
      floor = std::max(floor, gamma * 2 * s_vdw);
    }
    if (!sc.has("bonds")) continue;
    // the applied loads of this stage and the ones before (a relaxation usually holds them)
    double F = 0, M = 0, lever = 0;
    for (std::size_t j = 0; j <= k && j < sc.stages.size(); ++j)
      for (const ActionSpec& a : sc.stages[j].actions) {
        const double v = std::sqrt(a.value[0] * a.value[0] + a.value[1] * a.value[1] + a.value[2] * a.value[2]);
        if (a.type == ActionType::Force) F = std::max(F, v);
        if (a.type == ActionType::Moment) M = std::max(M, v);
        if (a.type == ActionType::BendLoop) {
          const double contour = (h.tubes.at(a.tube).count - 1) * T;
          M = std::max(M, p.kn * p.bend_inertia * T * 2 * M_PI / (contour - a.overlap));
        }
      }
    for (const TubeLayout& t : h.tubes) lever = std::max(lever, (t.count - 1) * T);
    const double Fb = F, Mb = M + F * lever;
    floor = std::max({floor, gamma * 2 * Fb, gamma * 2 * (Mb + 1.5 * T * Fb) / R});
  }
  return floor;
}

// The smallest dt / dt_c an undamped dynamics stage may use in a mixed-precision run.
inline double mixed_min_step_fraction() { return std::sqrt(FloatLawBudget::law_relative_error); }

// Throws SceneError where the scene asks mixed precision for something it cannot give.
// dt: the run's step; dt_c: the undamped critical step (ps).
inline void check_mixed_precision(const Scene& sc, const HostSystem& h, double dt, double dt_c) {
  if (sc.precision.forces != ForcePrecision::Mixed) return;
  char buf[720];
  for (std::size_t k = 0; k < sc.stages.size(); ++k) {
    const StageSpec& st = sc.stages[k];
    if (st.until_max_force > 0) {
      const double floor = mixed_residual_floor(sc, h, k);
      if (st.until_max_force < floor) {
        std::snprintf(buf, sizeof buf,
                      "%.3g eV/A is below what the float force laws of [precision] forces = \"mixed\" resolve here "
                      "(%.3g eV/A: gamma = %.2g of the largest load terms a relaxed state holds, vdW pair parts at "
                      "the well and the bond loads of the applied loads; see src/run/precision_policy.hpp); use "
                      "forces = \"double\" or a tolerance >= %.3g eV/A",
                      st.until_max_force, floor, FloatLawBudget::law_relative_error, floor);
        throw SceneError(sc.source, "stage[" + std::to_string(k) + "].until_max_force", buf);
      }
    }
    const bool damped =
        (sc.has("local_damping") && (st.local_alpha < 0 ? sc.damping.local_alpha : st.local_alpha) > 0) ||
        (sc.has("viscous_damping") && (st.viscous_rate < 0 ? sc.damping.viscous_rate : st.viscous_rate) > 0);
    if (st.method == StageMethod::Dynamics && !damped && dt < mixed_min_step_fraction() * dt_c) {
      std::snprintf(
          buf, sizeof buf,
          "\"mixed\" with an undamped stage (stage[%zu]) at dt = %.3g x the critical step: below %.2g (= "
          "sqrt(gamma), gamma = %.2g the float laws' relative error) the integrator's energy error (dt/dt_c)^2 "
          "is smaller than the float forces' and the energy record measures rounding; use \"double\" or a "
          "larger dt",
          k, dt / dt_c, mixed_min_step_fraction(), FloatLawBudget::law_relative_error);
      throw SceneError(sc.source, "precision.forces", buf);
    }
  }
}

}  // namespace cntdem
