#pragma once
// FIRE energy minimisation (Bitzek et al., PRL 97, 170201 (2006), with the
// step-size safeguards of FIRE 2.0, Guenole et al., Comput. Mater. Sci. 175,
// 109584 (2020)) over translations and rotations: MD with an adaptive step,
// velocities steered toward the force, and a full stop whenever the power
// P = F.v + T.w turns negative.
//
// Translations (v, F) and rotations (w, T) are two families with their own
// units, so the steering v <- (1 - a) v + a |v| F/|F| is done for each family
// with its own norms; the power, in eV/ps for both, is their sum.
//
// Each step: (1) the controller reads P and the norms at the current state,
// (2) one kernel steers (or zeroes) the velocities, kicks them with dt F/m and
// drifts the positions by dt v, orientations by exp(dt w). The drift uses the
// very velocities left in the state, so the incremental bond law, which
// integrates v dt, sees exactly the motion that happened.
// Kinematically driven (masked) components are left alone; the stability
// guard freezes an element whose velocities leave the physical range.
#include <cmath>

#include "kick_drift.hpp"
#include "motion_watch.hpp"
#include "stability_guard.hpp"
#include "system_state.hpp"
#include "units.hpp"
#include "vec3.hpp"

namespace cntdem {

// Scene parameters ([stage.fire]); times as fractions of the (undamped)
// critical step. dt_max = 0.5: the steering adds to the kick, and on a loaded
// 21-element beam FIRE's stiff axial modes went unstable from ~0.7 dt_c (P < 0
// restarts every few steps); 0.5-0.6 converged fastest. alpha_start = 0.25 as
// in FIRE 2.0.
struct FireParams {
  double dt_start = 0.5;      // initial step / dt_c
  double dt_max = 0.5;        // largest step / dt_c
  double dt_min = 0.02;       // smallest step / dt_c
  double alpha_start = 0.25;  // initial steering
  double f_alpha = 0.99;      // steering decay on good steps
  double f_inc = 1.1;         // step growth on good steps
  double f_dec = 0.5;         // step cut when P <= 0
  int n_delay = 5;            // good steps before dt grows and alpha decays
};

// Power and squared norms over the free degrees of freedom.
struct FireSums {
  double power = 0;       // F.v + T.w, eV/ps
  double v2 = 0, f2 = 0;  // translations
  double w2 = 0, t2 = 0;  // rotations
};

template <class ExecSpace>
FireSums fire_sums(const SystemState<ExecSpace>& s) {
  auto v = s.v, w = s.omega, f = s.force, t = s.torque;
  auto mask = s.dof_mask;
  FireSums out;
  Kokkos::parallel_reduce(
      "cntdem::fire::power", Kokkos::RangePolicy<ExecSpace>(0, s.n),
      KOKKOS_LAMBDA(const int i, double& p, double& v2, double& f2, double& w2, double& t2) {
        const int m = mask(i);
        for (int c = 0; c < 3; ++c) {
          if (!(m & (1 << c))) {
            p += f(i, c) * v(i, c);
            v2 += v(i, c) * v(i, c);
            f2 += f(i, c) * f(i, c);
          }
          if (!(m & (8 << c))) {
            p += t(i, c) * w(i, c);
            w2 += w(i, c) * w(i, c);
            t2 += t(i, c) * t(i, c);
          }
        }
      },
      out.power, out.v2, out.f2, out.w2, out.t2);
  return out;
}

// The host-side FIRE controller: step size and steering from the power.
class FireController {
 public:
  FireController() = default;
  // dt_critical in ps scales the fractions of FireParams.
  FireController(const FireParams& p, double dt_critical)
      : p_(p),
        dt_(p.dt_start * dt_critical),
        dt_max_(p.dt_max * dt_critical),
        dt_min_(p.dt_min * dt_critical),
        alpha_(p.alpha_start) {}

  struct Decision {
    double dt = 0;                // step to take, ps
    bool stop = false;            // zero all free velocities first
    double mix_v = 0, mix_w = 0;  // steering: v <- (1 - alpha) v + mix_v F (likewise w with T)
    double keep = 1;              // 1 - alpha
  };

  Decision decide(const FireSums& s) {
    Decision d;
    if (s.power > 0) {
      if (++n_pos_ > p_.n_delay) {
        dt_ = std::min(dt_ * p_.f_inc, dt_max_);
        alpha_ *= p_.f_alpha;
      }
    } else {
      n_pos_ = 0;
      dt_ = std::max(dt_ * p_.f_dec, dt_min_);
      alpha_ = p_.alpha_start;
      d.stop = true;
      ++restarts_;
    }
    d.dt = dt_;
    if (!d.stop) {
      d.keep = 1.0 - alpha_;
      d.mix_v = s.f2 > 0 ? alpha_ * std::sqrt(s.v2 / s.f2) : 0.0;
      d.mix_w = s.t2 > 0 ? alpha_ * std::sqrt(s.w2 / s.t2) : 0.0;
    }
    return d;
  }

  double dt() const { return dt_; }
  double alpha() const { return alpha_; }
  long restarts() const { return restarts_; }

  // What changes from step to step (a checkpoint keeps it; the limits come
  // from the stage's parameters again).
  struct State {
    double dt = 0, alpha = 0;
    int n_pos = 0;
    long restarts = 0;
  };
  State state() const { return {dt_, alpha_, n_pos_, restarts_}; }
  void set_state(const State& s) {
    dt_ = s.dt;
    alpha_ = s.alpha;
    n_pos_ = s.n_pos;
    restarts_ = s.restarts;
  }

 private:
  FireParams p_;
  double dt_ = 0, dt_max_ = 0, dt_min_ = 0, alpha_ = 0;
  int n_pos_ = 0;
  long restarts_ = 0;
};

// Steer (or stop), kick, drift: one FIRE step of the free degrees of freedom; with a watch, also
// its measure (motion_watch.hpp).
template <class ExecSpace>
void fire_step(const SystemState<ExecSpace>& s, const FireController::Decision& dec,
               const StabilityGuard<ExecSpace>& guard, const MotionWatch<ExecSpace>* watch = nullptr) {
  const SystemState<ExecSpace> st = s;
  auto v = s.v, w = s.omega, f = s.force, t = s.torque;
  auto mass = s.mass, inertia = s.inertia;
  auto mask = s.dof_mask;
  const double dt = dec.dt, keep = dec.stop ? 0.0 : dec.keep, mix_v = dec.mix_v, mix_w = dec.mix_w;
  const StabilityGuard<ExecSpace> g = guard;
  move_elements(
      "cntdem::fire::step", s, watch, KOKKOS_LAMBDA(const int i) {
        if (g.frozen(i)) return;
        const int m = mask(i);
        const double am = dt * kAccel / mass(i), ai = dt * kAccel / inertia(i);
        for (int c = 0; c < 3; ++c) {
          if (!(m & (1 << c))) v(i, c) = keep * v(i, c) + mix_v * f(i, c) + am * f(i, c);
          if (!(m & (8 << c))) w(i, c) = keep * w(i, c) + mix_w * t(i, c) + ai * t(i, c);
        }
        if (g.trips(i, m, v, w)) return;
        drift(i, dt, st);
      });
}

}  // namespace cntdem
