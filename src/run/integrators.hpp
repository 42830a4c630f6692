#pragma once
// The time integrators as objects: leapfrog, velocity Verlet and FIRE. Each
// launches the kernels of its scheme (kernels/leapfrog.hpp,
// velocity_verlet.hpp, fire.hpp), which share one kick and one drift body
// (kernels/kick_drift.hpp) and apply damping fused into the kick. The step
// loop asks an integrator for two things: to close the step once its forces
// are known (velocity Verlet's second half kick; nothing for the others), and
// to move the system from x(t) to x(t + h).
#include "damping.hpp"
#include "fire.hpp"
#include "leapfrog.hpp"
#include "motion_watch.hpp"
#include "run/kernel_timers.hpp"
#include "stability_guard.hpp"
#include "system_state.hpp"
#include "velocity_verlet.hpp"

namespace cntdem {

// What every integrator reads: the stage's damping and the stability guard.
template <class ExecSpace>
struct IntegrationContext {
  double dt = 0;  // ps, the run's time step
  Damping damping;
  bool damped = false;
  StabilityGuard<ExecSpace>* guard = nullptr;  // guard->step is set to the step being taken
  KernelTimers* timers = nullptr;
  // The neighbour list's watch on the motion (motion_watch.hpp), or null: every move measures
  // it in its own kernel.
  MotionWatch<ExecSpace>* watch = nullptr;
};

template <class ExecSpace>
class TimeIntegrator {
 public:
  using S = SystemState<ExecSpace>;
  using Context = IntegrationContext<ExecSpace>;
  virtual ~TimeIntegrator() = default;
  virtual const char* name() const = 0;
  // After the step's forces: closes a step the last move left open. True when it ran.
  virtual bool close(const S&, const Context&) { return false; }
  // x(t) -> x(t + h); returns h, ps (the time the velocities moved the system over). With
  // c.watch, the move must measure it from the positions it wrote (move_elements does): the
  // simulation takes the measure as valid after every move.
  virtual double move(const S& s, const Context& c) = 0;
};

template <class ExecSpace>
class LeapfrogIntegrator final : public TimeIntegrator<ExecSpace> {
 public:
  using typename TimeIntegrator<ExecSpace>::S;
  using typename TimeIntegrator<ExecSpace>::Context;
  const char* name() const override { return "leapfrog"; }
  double move(const S& s, const Context& c) override {
    if (c.damped)
      c.timers->time("integrate::leapfrog_damped",
                     [&] { leapfrog_step<ExecSpace, true>(s, c.dt, c.damping, *c.guard, c.watch); });
    else
      c.timers->time("integrate::leapfrog",
                     [&] { leapfrog_step<ExecSpace, false>(s, c.dt, c.damping, *c.guard, c.watch); });
    return c.dt;
  }
};

// Kick-drift-kick: the move opens the step (half kick, drift) and leaves it
// pending; the next force evaluation closes it with the second half kick.
template <class ExecSpace>
class VelocityVerletIntegrator final : public TimeIntegrator<ExecSpace> {
 public:
  using typename TimeIntegrator<ExecSpace>::S;
  using typename TimeIntegrator<ExecSpace>::Context;
  const char* name() const override { return "velocity_verlet"; }
  bool close(const S& s, const Context& c) override {
    if (!pending_) return false;
    pending_ = false;
    if (c.damped)
      c.timers->time("integrate::velocity_verlet_damped",
                     [&] { velocity_verlet_close<ExecSpace, true>(s, c.dt, c.damping, *c.guard); });
    else
      c.timers->time("integrate::velocity_verlet",
                     [&] { velocity_verlet_close<ExecSpace, false>(s, c.dt, c.damping, *c.guard); });
    return true;
  }
  double move(const S& s, const Context& c) override {
    if (c.damped)
      c.timers->time("integrate::velocity_verlet_damped",
                     [&] { velocity_verlet_open<ExecSpace, true>(s, c.dt, c.damping, *c.guard, c.watch); });
    else
      c.timers->time("integrate::velocity_verlet",
                     [&] { velocity_verlet_open<ExecSpace, false>(s, c.dt, c.damping, *c.guard, c.watch); });
    pending_ = true;
    return c.dt;
  }
  // A drift awaiting its closing half kick (checkpointed).
  bool pending() const { return pending_; }
  void set_pending(bool p) { pending_ = p; }

 private:
  bool pending_ = false;
};

// FIRE minimisation: the controller picks the step and the steering from the
// power F.v; the kernel steers, kicks and drifts. No damping.
template <class ExecSpace>
class FireIntegrator final : public TimeIntegrator<ExecSpace> {
 public:
  using typename TimeIntegrator<ExecSpace>::S;
  using typename TimeIntegrator<ExecSpace>::Context;
  const char* name() const override { return "fire"; }
  double move(const S& s, const Context& c) override {
    FireSums sums;
    c.timers->time("fire::power", [&] { sums = fire_sums(s); });
    const FireController::Decision d = controller_.decide(sums);
    c.timers->time("fire::step", [&] { fire_step(s, d, *c.guard, c.watch); });
    return d.dt;
  }
  FireController& controller() { return controller_; }
  const FireController& controller() const { return controller_; }

 private:
  FireController controller_;
};

}  // namespace cntdem
