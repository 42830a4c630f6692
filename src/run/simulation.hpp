#pragma once
// One simulation on one execution space: the element state in Views, the
// pipeline of force stages the scene asked for, the stage protocol (loads,
// drives, stop criteria) and the time integration (leapfrog, velocity Verlet,
// or FIRE minimisation in a stage that asks for it).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bend_loop_drive.hpp"
#include "system/host_system.hpp"
#include "run/box_setup.hpp"
#include "run/checkpoint_rules.hpp"
#include "fire.hpp"
#include "group_actions.hpp"
#include "leapfrog.hpp"
#include "observables.hpp"
#include "io/checkpoint_file.hpp"
#include "run/fault_injection.hpp"
#include "effects/effect_catalog.hpp"
#include "run/force_stage_factory.hpp"
#include "run/force_stage.hpp"
#include "run/kernel_timers.hpp"
#include "run/precision_policy.hpp"
#include "run/state_registry.hpp"
#include "run/total_bond_stage.hpp"
#include "scene/scene.hpp"
#include "stability_guard.hpp"
#include "velocity_verlet.hpp"

namespace cntdem {

// Energies and health at one step, measured between the force evaluation and
// the position update (x and F at time t; velocities at t - dt/2 for leapfrog,
// at t for velocity Verlet).
struct Thermo {
  long step = 0;
  double time = 0;  // ps
  std::vector<std::pair<std::string, double>> energies;  // the pipeline's energy terms, in its order ("bond", "vdw")
  Observables obs;
  double torque_scale = 0;  // 1/R: counts a residual torque M as a force M/R
  double kinetic() const { return obs.kinetic_translational + obs.kinetic_rotational; }
  // The stop criterion of relaxation stages: the largest unbalanced force or
  // torque (as force at the element radius) on a free element, eV/A.
  double residual() const { return std::max(obs.max_residual_force, obs.max_residual_torque * torque_scale); }
  // A term of an effect not in the pipeline is 0.
  double energy(const std::string& name) const {
    for (const auto& [n, e] : energies)
      if (n == name) return e;
    return 0;
  }
  double potential() const {
    double p = 0;
    for (const auto& [n, e] : energies) p += e;
    return p;
  }
  double total() const { return kinetic() + potential(); }
};

// Host copies of the state, for output and analysis.
struct HostState {
  std::vector<double> x, v, q, omega, force, torque;
  std::vector<int> vdw_choice_count;               // per element, when vdW runs
};

// Raised when the state stops being finite; names the element and step.
class NonFiniteError : public std::runtime_error {
 public:
  NonFiniteError(int element, long step, const std::string& what)
      : std::runtime_error(what), element_(element), step_(step) {}
  int element() const { return element_; }
  long step() const { return step_; }

 private:
  int element_;
  long step_;
};

// Raised by the stability guard: an element moves faster than any stable run
// can (see kernels/stability_guard.hpp); names the element and step.
class InstabilityError : public std::runtime_error {
 public:
  InstabilityError(int element, long step, const std::string& what)
      : std::runtime_error(what), element_(element), step_(step) {}
  int element() const { return element_; }
  long step() const { return step_; }

 private:
  int element_;
  long step_;
};

// Critical time step (ps) of the stiffest bond mode over all tube types. Local
// damping stiffens a decelerating mode by (1 + alpha) (the damping force then
// adds to the restoring force), so the leapfrog limit drops by sqrt(1 + alpha).
inline double critical_time_step(const HostSystem& h, const Scene& sc) {
  double dt = 1e300;
  for (const auto& t : h.types) dt = std::min(dt, t.dt_critical);
  if (sc.has("local_damping")) {
    double alpha = sc.damping.local_alpha;
    for (const auto& st : sc.stages) alpha = std::max(alpha, st.local_alpha);
    dt /= std::sqrt(1.0 + alpha);
  }
  return dt;
}

// The time step a scene runs with; refuses a given dt above the critical one
// unless the scene explicitly allows it.
inline double choose_time_step(const Scene& sc, const HostSystem& h) {
  const double dtc = critical_time_step(h, sc);
  if (sc.time.dt <= 0) return sc.time.safety * dtc;
  if (sc.time.dt > dtc && !sc.time.allow_above_critical)
    throw SceneError(sc.source, "time.dt",
                     "dt = " + std::to_string(sc.time.dt * 1e3) + " fs exceeds the critical step " +
                         std::to_string(dtc * 1e3) + " fs of the stiffest bond mode" +
                         (sc.has("local_damping") ? " (with local damping: sqrt(m/(kn A))/sqrt(1+alpha))" : "") +
                         "; use a smaller dt, 'safety' (fraction of the critical step), or set "
                         "allow_above_critical = true");
  return sc.time.dt;
}

template <class ExecSpace>
class Simulation {
 public:
  using S = SystemState<ExecSpace>;

  Simulation(const Scene& scene, const HostSystem& host);

  double dt() const { return dt_; }
  long step_count() const { return step_; }
  double time() const { return time_; }
  const S& state() const { return s_; }
  const KernelTimers& timers() const { return timers_; }
  // Per-kernel times (each kernel group fenced); off by default.
  void set_profiling(bool on) { timers_.set_profiling(on); }
  const Scene& scene() const { return scene_; }
  const HostSystem& host() const { return host_; }
  const VdwStage<ExecSpace>* vdw() const { return vdw_; }
  // The bond stage (either formulation), or null when the scene has no bonds.
  const ForceStage<ExecSpace>* bonds() const {
    for (const auto& st : stages_)
      if (st->label() == "bonds") return st.get();
    return nullptr;
  }
  std::vector<const ForceStage<ExecSpace>*> force_stages() const {
    std::vector<const ForceStage<ExecSpace>*> out;
    for (const auto& st : stages_) out.push_back(st.get());
    return out;
  }
  // The energy terms the pipeline reports, with zero values (for column
  // headers before the first step): named by the effects' schemas, so no
  // energy is computed for them.
  Thermo thermo_layout() const {
    Thermo t;
    for (const auto& st : stages_)
      for (const auto& name : find_effect(st->label())->energies) t.energies.push_back({name, 0.0});
    return t;
  }
  bool minimizing() const { return fire_active_; }
  const FireController& fire() const { return fire_; }
  std::vector<std::string> pipeline() const {
    std::vector<std::string> out;
    for (const auto& st : stages_) out.push_back(st->label());
    return out;
  }

  // Enter a protocol stage: drop the previous stage's constraints, set up its
  // loads and drives.
  void begin_stage(const StageSpec& st);

  // Forces at the current positions; kept separate from the update so that
  // thermo and frames see x(t) and F(t) together.
  // Incremental bonds integrate the motion since the last call (the velocities
  // in the state times the step that moved it), so forces are computed at most
  // once per step. After a velocity Verlet drift this also closes the step
  // with the second half kick, so velocities are at full steps from here on.
  void compute_forces();

  // Drives, then the position update; advances the clock.
  void advance();

  void step() {
    compute_forces();
    advance();
  }

  Thermo thermo();

  // Throws InstabilityError when an element outruns the stability guard,
  // NonFiniteError naming the first bad element when the state is not finite.
  void check_health();

  HostState download() const;

  // The stability guard (kernels/stability_guard.hpp): the update kernels
  // freeze any element whose free velocity reaches a bond length, or whose
  // spin a radian, per critical step; an unstable integration crosses that
  // long before inf/NaN. Here the record is read and the run stopped.
  void check_stability();

  // Checks every stage's actions now, so that a bad one is refused before the
  // run starts (and before any output is written), not when its stage begins.
  void validate_protocol() const;

  // ---- checkpoint, restart and the NaN trap ---------------------------------
  // A checkpoint is taken at the start of a step (after advance(), before
  // compute_forces()): the incremental bond memory has not yet absorbed the
  // step's motion, so a restart recomputes the step's forces exactly.
  using Registry = StateRegistry<ExecSpace>;

  bool at_step_start() const { return forces_step_ != step_; }
  int stage_index() const { return stage_index_; }
  const Registry& state_registry() const { return registry_; }

  // The full state now (at the start of a step), for a checkpoint file.
  io::CheckpointData checkpoint() const {
    if (!at_step_start()) throw std::logic_error("Simulation::checkpoint: only at the start of a step");
    return checkpoint_of(Registry::Copy::Live, clock());
  }

  // Continues from a checkpoint of this scene (the caller compared the scene):
  // state, clock and protocol stage. `file` names the checkpoint in errors.
  void restore(const io::CheckpointData& c, const std::string& file);

  // NaN trap: a device copy of the state at the start of a checked step ...
  void take_snapshot();
  // ... becomes the last good state once that step's forces passed the check.
  void snapshot_passed();
  bool has_good_state() const { return has_good_; }
  long good_step() const { return has_good_ ? good_clock_.step : -1; }
  io::CheckpointData good_checkpoint() const { return checkpoint_of(Registry::Copy::Good, good_clock_); }

  // Where a non-finite value came from.
  struct NonFiniteOrigin {
    bool found = false;
    long step = -1;          // the step whose effect produced it
    int element = -1;
    std::string effect;      // bonds, vdw, actions, integration, ... or "restored state"
    std::string what;        // "non-finite value" or "stability limit exceeded" (the guard froze the element)
    std::string error;       // an exception the replay met instead
    long replayed_from = -1; // the good state the replay started from
  };

  // Replays from the last good state to `detected_step` (re-applying any
  // injected fault), checking every element after every effect; returns the
  // first effect whose output is not finite (or trips the stability guard). Runs are deterministic, so the
  // replay meets the same values. Leaves the simulation in the replayed state.
  NonFiniteOrigin trace_non_finite(long detected_step);

  // Test hook: poison one element right after an effect at a step.
  void inject_fault(const FaultInjection& f) {
    if (f.armed() && (f.element < 0 || f.element >= s_.n))
      throw std::invalid_argument("inject_fault: element " + std::to_string(f.element) + " out of range");
    fault_ = f;
  }

  // Progress in [0,1] of the current stage after `ahead` more steps.
  double stage_progress(long ahead) const {
    if (!stage_) return 1.0;
    const double p = static_cast<double>(step_ - stage_start_ + ahead) / static_cast<double>(stage_->steps);
    return p < 0 ? 0 : (p > 1 ? 1 : p);
  }

 private:
  // The scene's damping, or a stage's override (values >= 0).
  void set_damping(double local_alpha, double viscous_rate);
  static double smooth_ramp(double f) { return 0.5 * (1.0 - std::cos(M_PI * f)); }
  static double ramp_factor(const std::string& ramp, double f) {
    if (ramp == "linear") return f;
    if (ramp == "smooth") return smooth_ramp(f);
    return 1.0;
  }
  static std::string join(const std::vector<std::string>& v) {
    std::string o;
    for (const auto& s : v) o += (o.empty() ? "" : ", ") + s;
    return o;
  }
  template <class V>
  static std::vector<double> copy_vec(const V& view, int comps) {
    auto m = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), view);
    std::vector<double> out(view.extent(0) * comps);
    for (std::size_t i = 0; i < view.extent(0); ++i)
      for (int c = 0; c < comps; ++c) out[comps * i + c] = m(i, c);
    return out;
  }

  // ---- checkpoint, restart and the NaN trap: internals ----------------------
  struct Clock {
    long step = 0;
    int stage_index = -1;
    long stage_start = 0;
    double last_move_dt = 0;      // the step of the last position update (0 before any)
    bool pending_close = false;   // velocity Verlet: the drift awaits its closing half kick
    FireController::State fire;   // a FIRE stage's controller
  };
  struct StageEntry {
    long step;
    int stage;
    bool after_compute;  // entered after this step's forces were computed (early stop of the previous stage)
  };
  Clock clock() const { return {step_, stage_index_, stage_start_, last_move_dt_, pending_close_, fire_.state()}; }
  // The integrator's state between steps, as named values in the checkpoint.
  static std::vector<std::pair<std::string, double>> integrator_values(const Clock& k) {
    return {{"last_move_dt", k.last_move_dt},
            {"pending_close", k.pending_close ? 1.0 : 0.0},
            {"fire.dt", k.fire.dt},
            {"fire.alpha", k.fire.alpha},
            {"fire.n_pos", static_cast<double>(k.fire.n_pos)},
            {"fire.restarts", static_cast<double>(k.fire.restarts)}};
  }
  static Clock clock_from(const io::CheckpointData& c, const std::string& file) {
    Clock k;
    k.step = c.step;
    k.stage_index = c.stage_index;
    k.stage_start = c.stage_start;
    auto value = [&](const char* name) {
      for (const auto& [n, v] : c.integrator)
        if (n == name) return v;
      throw io::CheckpointError(file, std::string("lacks the integrator value '") + name + "' (written by another build?)");
    };
    k.last_move_dt = value("last_move_dt");
    k.pending_close = value("pending_close") != 0;
    k.fire.dt = value("fire.dt");
    k.fire.alpha = value("fire.alpha");
    k.fire.n_pos = static_cast<int>(value("fire.n_pos"));
    k.fire.restarts = static_cast<long>(value("fire.restarts"));
    return k;
  }

  void register_state();

  io::CheckpointData checkpoint_of(typename Registry::Copy c, const Clock& k) const;

  // State from a checkpoint's arrays (Copy::Live) or a device copy, then the
  // clock and the stage's actions; stages redo what depends on their state.
  void restore_from(const io::CheckpointData& c, typename Registry::Copy from, const Clock& k, const std::string& file);

  void note_stage_entry(const StageSpec& st);
  // During a replay: enter the stages the run entered at this step.
  void enter_recorded_stages(bool after_compute);

  void after_effect(const std::string& effect);

  BendLoopDrive make_bend_loop_drive(const ActionSpec& a) const;
  // What to change after the stability guard tripped: the time step, or the
  // stage's loads when the step is within the critical one.
  std::string instability_advice(double dt_critical) const;

  void upload();

  const Scene& scene_;
  const HostSystem& host_;
  S s_;
  double dt_;
  long step_ = 0;
  double time_ = 0;
  long forces_step_ = -1;
  double last_move_dt_ = 0;     // the step of the last position update (0 before any)
  bool velocity_verlet_ = false;
  bool pending_close_ = false;  // a velocity Verlet drift awaits its closing half kick
  bool fire_active_ = false;
  FireController fire_;
  double dt_undamped_ = 0;      // critical step without damping, ps
  double guard_speed_ = 0, guard_spin_ = 0;  // stability guard limits, A/ps and rad/ps
  StabilityGuard<ExecSpace> guard_;
  double torque_scale_ = 0;
  std::vector<std::unique_ptr<ForceStage<ExecSpace>>> stages_;
  VdwStage<ExecSpace>* vdw_ = nullptr;
  Damping damping_;
  bool damped_ = false;
  const StageSpec* stage_ = nullptr;
  long stage_start_ = 0;
  std::vector<std::pair<GroupAction, std::string>> actions_;
  std::vector<BendLoopDrive> drives_;
  KernelTimers timers_;
  // checkpoint, restart and the NaN trap
  Registry registry_;
  int stage_index_ = -1;
  std::vector<StageEntry> stage_entries_;
  Clock pending_clock_, good_clock_;
  bool has_pending_ = false, has_good_ = false;
  bool restoring_ = false, replaying_ = false;
  FaultInjection fault_;
  std::function<void(const std::string&)> probe_;
};

template <class ExecSpace>
Simulation<ExecSpace>::Simulation(const Scene& scene, const HostSystem& host)
      : scene_(scene), host_(host), dt_(choose_time_step(scene, host)) {
  upload();
  velocity_verlet_ = scene.time.integrator == "velocity_verlet";
  // the pipeline: the scene's force effects, in the catalog's order
  for (const auto& effect : effect_catalog()) {
    if (effect.point != EffectSchema::Point::Forces || !scene.has(effect.name)) continue;
    auto st = make_force_stage(effect, s_, scene, host);
    if (!st) continue;
    if (auto* v = dynamic_cast<VdwStage<ExecSpace>*>(st.get())) vdw_ = v;
    stages_.push_back(std::move(st));
  }
  set_damping(-1, -1);
  double rmin = 1e300, spacing = 1e300;
  dt_undamped_ = 1e300;
  for (const auto& p : host.types) {
    rmin = std::min(rmin, p.radius);
    spacing = std::min(spacing, p.spacing);
    dt_undamped_ = std::min(dt_undamped_, p.dt_critical);
  }
  check_mixed_precision(scene, host, dt_, dt_undamped_);  // refuses what float laws cannot resolve
  torque_scale_ = 1.0 / rmin;
  guard_speed_ = spacing / dt_undamped_;
  guard_spin_ = 1.0 / dt_undamped_;
  guard_ = StabilityGuard<ExecSpace>(s_.n, guard_speed_, guard_spin_);
  register_state();
}

template <class ExecSpace>
auto Simulation<ExecSpace>::begin_stage(const StageSpec& st) -> void {
  note_stage_entry(st);
  stage_ = &st;
  set_damping(st.local_alpha, st.viscous_rate);
  fire_active_ = st.method == "fire";
  if (fire_active_) {
    // FIRE steers the velocities itself: no damping, and a fresh controller
    // (steps in units of the undamped critical step)
    damping_ = Damping{};
    damped_ = false;
    FireParams fp;
    fp.dt_max = st.fire.dt_max;
    fp.dt_start = st.fire.dt_start > 0 ? st.fire.dt_start : std::min(dt_ / dt_undamped_, fp.dt_max);
    fp.dt_min = std::min(st.fire.dt_min, fp.dt_start);
    fp.alpha_start = st.fire.alpha_start;
    fp.f_alpha = st.fire.f_alpha;
    fp.f_inc = st.fire.f_inc;
    fp.f_dec = st.fire.f_dec;
    fp.n_delay = st.fire.n_delay;
    fire_ = FireController(fp, dt_undamped_);
  }
  stage_start_ = step_;
  clear_dof_mask(s_);
  actions_.clear();
  drives_.clear();
  for (const auto& a : st.actions) {
    if (a.type == "bend_loop") {
      drives_.push_back(make_bend_loop_drive(a));
      continue;
    }
    const GroupSpec* g = scene_.group(a.group);
    GroupAction ga;
    ga.first = host_.tubes.at(g->tube).first + g->first;
    ga.count = g->last - g->first + 1;
    ga.value = {a.value[0], a.value[1], a.value[2]};
    if (a.type == "fix") {
      ga.kind = ActionKind::Fix;
      ga.fix_mask = a.dofs == "all" ? kDofAll : a.dofs == "translation" ? (kDofX | kDofY | kDofZ) : (kDofRx | kDofRy | kDofRz);
    } else if (a.type == "velocity") {
      ga.kind = ActionKind::Velocity;
    } else if (a.type == "angular_velocity") {
      ga.kind = ActionKind::AngularVelocity;
    } else if (a.type == "force") {
      ga.kind = ActionKind::Force;
    } else {
      ga.kind = ActionKind::Moment;
    }
    actions_.push_back({ga, a.ramp});
  }
}

template <class ExecSpace>
auto Simulation<ExecSpace>::compute_forces() -> void {
  if (forces_step_ == step_) return;
  forces_step_ = step_;
  timers_.time("clear_forces", [&] { clear_forces(s_); });
  const StepContext ctx{step_, time_, dt_, last_move_dt_};
  for (auto& st : stages_) {
    st->compute(s_, ctx, timers_);
    after_effect(st->label());
  }
  if (stage_) {
    const double frac = stage_progress(1);
    for (const auto& action : actions_)  // (lambdas capture no structured bindings before C++20)
      timers_.time("actions::group", [&] { apply_group_action(s_, action.first, ramp_factor(action.second, frac)); });
    after_effect("actions");
  }
  if (pending_close_) {
    pending_close_ = false;
    guard_.step = step_;
    if (damped_)
      timers_.time("integrate::velocity_verlet_damped",
                   [&] { velocity_verlet_close<ExecSpace, true>(s_, dt_, damping_, guard_); });
    else
      timers_.time("integrate::velocity_verlet",
                   [&] { velocity_verlet_close<ExecSpace, false>(s_, dt_, damping_, guard_); });
    after_effect("integration");
  }
}

template <class ExecSpace>
auto Simulation<ExecSpace>::advance() -> void {
  if (stage_) {
    const double lam = smooth_ramp(stage_progress(1));
    for (const auto& d : drives_) timers_.time("actions::bend_loop", [&] { d.apply(s_, lam, dt_); });
    if (!drives_.empty()) after_effect("actions");
  }
  guard_.step = step_;
  if (fire_active_) {
    FireSums sums;
    timers_.time("fire::power", [&] { sums = fire_sums(s_); });
    const FireController::Decision d = fire_.decide(sums);
    timers_.time("fire::step", [&] { fire_step(s_, d, guard_); });
    last_move_dt_ = d.dt;
  } else if (velocity_verlet_) {
    if (damped_)
      timers_.time("integrate::velocity_verlet_damped",
                   [&] { velocity_verlet_open<ExecSpace, true>(s_, dt_, damping_, guard_); });
    else
      timers_.time("integrate::velocity_verlet",
                   [&] { velocity_verlet_open<ExecSpace, false>(s_, dt_, damping_, guard_); });
    pending_close_ = true;
    last_move_dt_ = dt_;
  } else {
    if (damped_)
      timers_.time("integrate::leapfrog_damped", [&] { leapfrog_step<ExecSpace, true>(s_, dt_, damping_, guard_); });
    else
      timers_.time("integrate::leapfrog", [&] { leapfrog_step<ExecSpace, false>(s_, dt_, damping_, guard_); });
    last_move_dt_ = dt_;
  }
  after_effect("integration");
  ++step_;
  time_ = step_ * dt_;  // no accumulated round-off
}

template <class ExecSpace>
auto Simulation<ExecSpace>::thermo() -> Thermo {
  Thermo t;
  t.step = step_;
  t.time = time_;
  for (const auto& st : stages_)
    for (const auto& e : st->energies()) t.energies.push_back(e);
  t.obs = measure(s_);
  t.torque_scale = torque_scale_;
  return t;
}

template <class ExecSpace>
auto Simulation<ExecSpace>::check_health() -> void {
  check_stability();
  const int bad = first_non_finite(s_);
  if (bad >= 0)
    throw NonFiniteError(bad, step_,
                         "non-finite state at step " + std::to_string(step_) + ", element " + std::to_string(bad) +
                             " (tube " + std::to_string(host_.tube[bad]) + ", index " + std::to_string(host_.index[bad]) +
                             "); effects in the pipeline: " + join(pipeline()));
  for (const auto& st : stages_) st->check();
}

template <class ExecSpace>
auto Simulation<ExecSpace>::download() const -> HostState {
  HostState h;
  h.x = copy_vec(s_.x, 3);
  h.v = copy_vec(s_.v, 3);
  h.omega = copy_vec(s_.omega, 3);
  h.force = copy_vec(s_.force, 3);
  h.torque = copy_vec(s_.torque, 3);
  auto qm = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s_.q);
  h.q.resize(4 * s_.n);
  for (int i = 0; i < s_.n; ++i)
    for (int c = 0; c < 4; ++c) h.q[4 * i + c] = qm(i, c);
  if (vdw_) {
    auto cm = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), vdw_->contact_count());
    h.vdw_choice_count.assign(cm.data(), cm.data() + s_.n);
  }
  return h;
}

template <class ExecSpace>
auto Simulation<ExecSpace>::check_stability() -> void {
  GuardTrip trip;
  timers_.time("observe::stability_guard", [&] { trip = first_trip(guard_); });
  if (trip.step < 0) return;
  const int e = trip.element;
  // (the failure path: whole mirrors, no strided device subviews)
  auto v = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s_.v);
  auto w = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s_.omega);
  const double speed = std::sqrt(v(e, 0) * v(e, 0) + v(e, 1) * v(e, 1) + v(e, 2) * v(e, 2));
  const double spin = std::sqrt(w(e, 0) * w(e, 0) + w(e, 1) * w(e, 1) + w(e, 2) * w(e, 2));
  // A NaN or inf velocity trips the guard too, but it is a non-finite
  // state (a NaN force or position upstream), not an unstable time step.
  if (!std::isfinite(speed) || !std::isfinite(spin))
    throw NonFiniteError(e, trip.step,
                         "non-finite state at step " + std::to_string(trip.step) + ", element " + std::to_string(e) +
                             " (tube " + std::to_string(host_.tube[e]) + ", index " + std::to_string(host_.index[e]) +
                             "): its " + (std::isfinite(speed) ? "spin" : "velocity") +
                             " became non-finite in the position update (the stability guard froze it); "
                             "effects in the pipeline: " + join(pipeline()));
  const double dtc = critical_time_step(host_, scene_);
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "unstable integration at step %ld: element %d (tube %d, index %d) reached %.3g A/ps and %.3g rad/ps, "
                "beyond one bond length (%.3g A/ps) or one radian (%.3g rad/ps) per critical time step; dt = %.4g fs "
                "is %.3g x the critical step %.4g fs%s. ",
                trip.step, e, host_.tube[e], host_.index[e], speed, spin, guard_speed_, guard_spin_, dt_ * 1e3,
                dt_ / dtc, dtc * 1e3, fire_active_ ? " (in a FIRE stage)" : "");
  throw InstabilityError(e, trip.step, buf + instability_advice(dtc));
}

template <class ExecSpace>
auto Simulation<ExecSpace>::instability_advice(double dtc) const -> std::string {
  if (dt_ > dtc * (1 + 1e-9)) return "Use a smaller dt or 'safety'.";
  // Within the critical step the integration is stable for the bonds as
  // they are, so the likely cause is a load no bond can hold: compare each
  // applied load per element with a natural scale of the tube.
  const TubeParams& p = host_.types.at(0);
  const double force_scale = p.youngs * p.area;  // stretches a bond by its own length
  std::string worst;
  double worst_ratio = 0;
  if (stage_)
    for (const auto& a : stage_->actions) {
      const GroupSpec* g = scene_.group(a.group);
      if (!g || (a.type != "force" && a.type != "moment" && a.type != "velocity" && a.type != "angular_velocity")) continue;
      const double mag = std::sqrt(a.value[0] * a.value[0] + a.value[1] * a.value[1] + a.value[2] * a.value[2]);
      const double per_element = mag / std::max(1, g->last - g->first + 1);
      double ratio = 0;
      std::string unit, scale;
      char num[96];
      if (a.type == "force") {
        ratio = per_element / force_scale, unit = "eV/A per element";
        std::snprintf(num, sizeof num, "E A = %.3g eV/A, the force that stretches a bond by its own length", force_scale);
      } else if (a.type == "moment") {
        ratio = per_element / (force_scale * p.radius), unit = "eV per element";
        std::snprintf(num, sizeof num, "E A R = %.3g eV", force_scale * p.radius);
      } else if (a.type == "velocity") {
        ratio = mag / guard_speed_, unit = "A/ps";
        std::snprintf(num, sizeof num, "the guard's %.3g A/ps", guard_speed_);
      } else {
        ratio = mag / guard_spin_, unit = "rad/ps";
        std::snprintf(num, sizeof num, "the guard's %.3g rad/ps", guard_spin_);
      }
      scale = num;
      if (ratio > worst_ratio) {
        char line[400];
        std::snprintf(line, sizeof line, "the %s on group '%s' (%.3g %s, %.3g x %s)", a.type.c_str(), a.group.c_str(),
                      a.type == "force" || a.type == "moment" ? per_element : mag, unit.c_str(), ratio, scale.c_str());
        worst = line, worst_ratio = ratio;
      }
    }
  std::string advice = "dt is within the critical step, so a smaller dt is unlikely to help: ";
  if (worst.empty()) return advice + "look for elements started overlapping or far too close, or initial velocities far too large.";
  return advice + "the largest load of stage '" + (stage_ ? stage_->name : std::string()) + "' is " + worst +
         (worst_ratio > 0.01 ? "; reduce it, or ramp it in (ramp = \"linear\" or \"smooth\")."
                             : "; it is small, so look for elements started overlapping or far too close.");
}

template <class ExecSpace>
auto Simulation<ExecSpace>::validate_protocol() const -> void {
  for (const auto& st : scene_.stages)
    for (const auto& a : st.actions)
      if (a.type == "bend_loop") make_bend_loop_drive(a);
}

// The run data of a checkpoint (/run, /run/integrator, /run/history), checked
// against the scene before a restore uses any of it: a file edited with its
// content hash recomputed passes the integrity checks, not these. (The arrays
// are checked by the state registry, with the rules they are registered with.)
// `integrator_names`: the integrator values this build keeps. Throws
// io::CheckpointError naming the file, the attribute, its value and the rule.
inline void check_checkpoint_run_data(const io::CheckpointData& c, const Scene& scene, const HostSystem& host,
                                      const std::vector<std::string>& integrator_names, const std::string& file) {
  auto refuse = [&](const std::string& what) { throw io::CheckpointError(file, what); };
  auto num = [](double v) { return exact_number_text(v); };
  const long nst = static_cast<long>(scene.stages.size());
  if (c.stage_index < 0 || c.stage_index >= nst)
    refuse("/run@stage_index = " + std::to_string(c.stage_index) + " is not a stage of this scene (0 <= s < " +
           std::to_string(nst) + ")");
  const StageSpec& stage = scene.stages[c.stage_index];
  if (c.step < 0) refuse("/run@step = " + std::to_string(c.step) + " is not a step (step >= 0)");
  if (c.stage_start < 0 || c.step < c.stage_start || c.step - c.stage_start >= stage.steps)
    refuse("/run@step = " + std::to_string(c.step) + " does not lie in stage " + std::to_string(c.stage_index) + " (\"" +
           stage.name + "\", " + std::to_string(stage.steps) + " steps) starting at /run@stage_start = " +
           std::to_string(c.stage_start));
  if (!(std::isfinite(c.dt) && c.dt > 0)) refuse("/run@dt_ps = " + num(c.dt) + " is not a positive finite time step");
  // (not compared with the scene's own choice: the run goes on with the step it was made with)
  const double dtc = critical_time_step(host, scene);
  if (c.dt > dtc * (1 + 1e-12) && !scene.time.allow_above_critical)
    refuse("/run@dt_ps = " + num(c.dt) + " exceeds this scene's critical time step " + num(dtc) +
           " ps, and the scene does not set allow_above_critical");
  const double time = static_cast<double>(c.step) * c.dt;
  if (!(std::fabs(c.time - time) <= 1e-12 * std::fabs(time)))
    refuse("/run@time_ps = " + num(c.time) + " is not /run@step * /run@dt_ps = " + num(time));
  if (c.last_frame_step < -1 || c.last_frame_step > c.step)
    refuse("/run@last_frame_step = " + std::to_string(c.last_frame_step) +
           " is not -1 (no frame yet) or a step up to /run@step = " + std::to_string(c.step));

  // the integrator: exactly the values this build keeps, each finite and in its range
  std::vector<std::string> seen;
  for (const auto& [name, v] : c.integrator) {
    const std::string where = "/run/integrator@" + name;
    if (std::find(integrator_names.begin(), integrator_names.end(), name) == integrator_names.end())
      refuse("holds the integrator value '" + name + "' that this run does not have (written by another build?)");
    if (std::find(seen.begin(), seen.end(), name) != seen.end()) refuse(where + " is given twice");
    seen.push_back(name);
    if (!std::isfinite(v)) refuse(where + " = " + num(v) + " is not finite");
    auto in = [&](double lo, double hi, const std::string& what) {
      if (!(v >= lo && v <= hi)) refuse(where + " = " + num(v) + " is not " + what);
    };
    auto whole = [&](double hi, const std::string& what) {
      if (!(v >= 0 && v <= hi && v == std::floor(v))) refuse(where + " = " + num(v) + " is not " + what);
    };
    if (name == "last_move_dt") in(0, HUGE_VAL, "a time step (>= 0)");
    if (name == "fire.dt") in(0, HUGE_VAL, "a FIRE step (>= 0)");
    if (name == "fire.alpha") in(0, 1, "a FIRE mixing factor (0 <= alpha <= 1)");
    if (name == "fire.n_pos") whole(std::numeric_limits<int>::max(), "a count of steps (a whole number >= 0)");
    if (name == "fire.restarts") whole(9e18, "a count of restarts (a whole number >= 0)");
    if (name == "pending_close") {
      if (v != 0 && v != 1) refuse(where + " = " + num(v) + " is not 0 or 1");
      if (v == 1 && scene.time.integrator != "velocity_verlet")
        refuse(where + " = 1 (a velocity Verlet step awaiting its closing half kick), but this scene integrates with " +
               scene.time.integrator);
    }
  }
  for (const auto& name : integrator_names)
    if (std::find(seen.begin(), seen.end(), name) == seen.end())
      refuse("lacks the integrator value '" + name + "' (written by another build?)");

  // the run history: the records of the stages before the checkpoint's stage
  // (the runner keeps one per finished stage; a bare Simulation none), in the
  // scene's order, one after the other
  nlohmann::json history;
  try {
    history = nlohmann::json::parse(c.history);
  } catch (const std::exception& e) {
    refuse(std::string("/run/history is not valid JSON: ") + e.what());
  }
  if (!history.is_array()) refuse("/run/history is not a list of stage records");
  if (history.size() > static_cast<std::size_t>(c.stage_index))
    refuse("/run/history holds " + std::to_string(history.size()) + " stage records, but a checkpoint in stage " +
           "/run@stage_index = " + std::to_string(c.stage_index) + " follows at most " + std::to_string(c.stage_index) +
           " (one per stage before it)");
  long end = 0;  // where the previous record's stage ended
  for (std::size_t k = 0; k < history.size(); ++k) {
    const nlohmann::json& r = history[k];
    const std::string where = "/run/history[" + std::to_string(k) + "]";
    if (!r.is_object()) refuse(where + " is not a stage record (an object)");
    for (const char* f : {"name", "method", "ended_by"})
      if (!r.contains(f) || !r[f].is_string()) refuse(where + " has no text field '" + f + "'");
    for (const char* f : {"first_step", "steps"})
      if (!r.contains(f) || !r[f].is_number_integer()) refuse(where + " has no integer field '" + f + "'");
    if (!r.contains("start_time_ps") || !r["start_time_ps"].is_number() || !std::isfinite(r["start_time_ps"].get<double>()))
      refuse(where + " has no finite field 'start_time_ps'");
    const StageSpec& st = scene.stages[k];
    if (r["name"] != st.name || r["method"] != st.method)
      refuse(where + " records stage \"" + r["name"].get<std::string>() + "\" (" + r["method"].get<std::string>() +
             "), but stage " + std::to_string(k) + " of this scene is \"" + st.name + "\" (" + st.method + ")");
    const long first = r["first_step"].get<long>(), steps = r["steps"].get<long>();
    if (first < end || first > c.stage_start)
      refuse(where + ".first_step = " + std::to_string(first) + " is not in [" + std::to_string(end) +
             ", /run@stage_start = " + std::to_string(c.stage_start) + "] (after the previous stage, before the checkpoint's)");
    if (steps < 0 || steps > c.stage_start - first)
      refuse(where + ".steps = " + std::to_string(steps) + " is not in [0, " + std::to_string(c.stage_start - first) +
             "] (the stage ends by /run@stage_start = " + std::to_string(c.stage_start) + ")");
    end = first + steps;
  }
}

template <class ExecSpace>
auto Simulation<ExecSpace>::restore(const io::CheckpointData& c, const std::string& file) -> void {
  // every value is checked before any is used (the arrays in registry_.load)
  std::vector<std::string> integrator_names;
  for (const auto& nv : integrator_values(Clock{})) integrator_names.push_back(nv.first);
  check_checkpoint_run_data(c, scene_, host_, integrator_names, file);
  dt_ = c.dt;  // the run goes on with the step it was made with
  restore_from(c, Registry::Copy::Live, clock_from(c, file), file);
}

template <class ExecSpace>
auto Simulation<ExecSpace>::take_snapshot() -> void {
  if (!at_step_start()) return;  // forces already computed (a stage began right after an early stop)
  registry_.take_pending();
  pending_clock_ = clock();
  has_pending_ = true;
}

template <class ExecSpace>
auto Simulation<ExecSpace>::snapshot_passed() -> void {
  if (!has_pending_ || pending_clock_.step != step_) return;
  registry_.promote_pending();
  std::swap(pending_clock_, good_clock_);
  has_good_ = true;
  has_pending_ = false;
}

template <class ExecSpace>
auto Simulation<ExecSpace>::trace_non_finite(long detected_step) -> NonFiniteOrigin {
  NonFiniteOrigin o;
  if (!has_good_ && !has_pending_) return o;
  const Clock k = has_good_ ? good_clock_ : pending_clock_;
  o.replayed_from = k.step;
  restore_from(io::CheckpointData{}, has_good_ ? Registry::Copy::Good : Registry::Copy::Pending, k, "");
  struct Found {};
  std::string last = "restored state";
  replaying_ = true;
  probe_ = [&](const std::string& effect) {
    last = effect;
    int bad = first_non_finite(s_);
    o.what = "non-finite value";
    if (bad < 0) {  // the stability guard stops a blow-up before it overflows: its first trip counts too
      const GuardTrip trip = first_trip(guard_);
      bad = trip.element;
      o.what = "stability limit exceeded";
    }
    if (bad < 0) return;
    o.found = true;
    o.step = step_;
    o.element = bad;
    o.effect = effect;
    throw Found{};
  };
  try {
    probe_("restored state");
    while (step_ <= detected_step) {
      enter_recorded_stages(false);
      compute_forces();
      if (step_ >= detected_step) break;
      enter_recorded_stages(true);
      advance();
    }
  } catch (const Found&) {
  } catch (const std::exception& e) {
    o.error = e.what();
    o.step = step_;
    o.effect = "after " + last;
  }
  probe_ = nullptr;
  replaying_ = false;
  return o;
}

template <class ExecSpace>
auto Simulation<ExecSpace>::set_damping(double local_alpha, double viscous_rate) -> void {
  damping_.local_alpha = scene_.has("local_damping") ? (local_alpha >= 0 ? local_alpha : scene_.damping.local_alpha) : 0.0;
  damping_.viscous_rate =
      scene_.has("viscous_damping") ? (viscous_rate >= 0 ? viscous_rate : scene_.damping.viscous_rate) : 0.0;
  damped_ = damping_.local_alpha > 0 || damping_.viscous_rate > 0;
}

template <class ExecSpace>
auto Simulation<ExecSpace>::register_state() -> void {
  // Each View with the rules a checkpoint's values must keep to be restored
  // (run/checkpoint_rules.hpp); a range rule goes before as_built, so that a
  // value out of range is named as such.
  using Rule = ValueRule;
  const std::int64_t tubes = static_cast<std::int64_t>(host_.tubes.size());
  std::int64_t longest_tube = 0;
  for (const auto& t : host_.tubes) longest_tube = std::max<std::int64_t>(longest_tube, t.count);
  // the dynamic state: finite; orientations unit (live runs renormalise them every step)
  registry_.add("element.x", s_.x, {Rule::finite()});
  registry_.add("element.v", s_.v, {Rule::finite()});
  registry_.add("element.omega", s_.omega, {Rule::finite()});
  registry_.add("element.q", s_.q, {Rule::unit_rows("a unit quaternion")});
  registry_.add("element.force", s_.force, {Rule::finite()});
  registry_.add("element.torque", s_.torque, {Rule::finite()});
  // static data: exactly what the scene builds
  registry_.add("element.mass", s_.mass, {Rule::positive(), Rule::as_built()});
  registry_.add("element.inertia", s_.inertia, {Rule::positive(), Rule::as_built()});
  registry_.add("element.radius", s_.radius, {Rule::positive(), Rule::as_built()});
  registry_.add("element.tube", s_.tube, {Rule::index_below(tubes, "a tube index", 't'), Rule::as_built()});
  registry_.add("element.index", s_.index,
                {Rule::index_below(longest_tube, "an element index within a tube"), Rule::as_built()});
  registry_.add("bond.ends", s_.bond_ends, {Rule::index_below(host_.n, "an element index"), Rule::as_built()});
  registry_.add("bond.stiffness", s_.bond_stiffness, {Rule::finite(), Rule::as_built()});
  // the held DOFs the stage's actions set: any combination of the kDof* bits
  registry_.add("element.dof_mask", s_.dof_mask, {Rule::integers_in(0, kDofAll, "a DOF mask of kDof* bits")});
  // the step an element tripped the stability guard at: a checkpoint holds
  // only states that passed the stability check, and any trip fails it
  registry_.add("integrator.guard_tripped", guard_.tripped,
                {Rule::integers_in(-1, -1, "-1 (never tripped: a checkpoint holds only states that passed the stability check)")});
  for (const auto& st : stages_) st->checkpoint_views(registry_);
}

template <class ExecSpace>
auto Simulation<ExecSpace>::checkpoint_of(typename Registry::Copy c, const Clock& k) const -> io::CheckpointData {
  io::CheckpointData d;
  d.scene_text = scene_.text;
  d.step = k.step;
  d.dt = dt_;
  d.time = k.step * dt_;
  d.stage_index = k.stage_index;
  d.stage_start = k.stage_start;
  d.integrator = integrator_values(k);
  d.arrays = registry_.save(c);
  return d;
}

template <class ExecSpace>
auto Simulation<ExecSpace>::restore_from(const io::CheckpointData& c, typename Registry::Copy from, const Clock& k, const std::string& file) -> void {
  step_ = k.step;
  time_ = step_ * dt_;
  restoring_ = true;
  if (k.stage_index >= 0) begin_stage(scene_.stages.at(k.stage_index));
  restoring_ = false;
  stage_start_ = k.stage_start;
  if (from == Registry::Copy::Live) registry_.load(c.arrays, file);
  else registry_.restore(from);
  last_move_dt_ = k.last_move_dt;
  pending_close_ = k.pending_close;
  fire_.set_state(k.fire);
  forces_step_ = -1;
  for (auto& st : stages_) st->after_restore(s_);
}

template <class ExecSpace>
auto Simulation<ExecSpace>::note_stage_entry(const StageSpec& st) -> void {
  stage_index_ = -1;
  for (std::size_t k = 0; k < scene_.stages.size(); ++k)
    if (&scene_.stages[k] == &st) stage_index_ = static_cast<int>(k);
  if (!restoring_ && !replaying_) stage_entries_.push_back({step_, stage_index_, forces_step_ == step_});
}

template <class ExecSpace>
auto Simulation<ExecSpace>::enter_recorded_stages(bool after_compute) -> void {
  for (const auto& e : stage_entries_)
    if (e.step == step_ && e.after_compute == after_compute && e.stage > stage_index_ && e.stage >= 0)
      begin_stage(scene_.stages[e.stage]);
}

template <class ExecSpace>
auto Simulation<ExecSpace>::after_effect(const std::string& effect) -> void {
  if (fault_.armed() && fault_.step == step_ && fault_.effect == effect) {
    const double nan = std::nan("");
    if (fault_.effect == "integration") Kokkos::deep_copy(Kokkos::subview(s_.x, fault_.element, 0), nan);
    else Kokkos::deep_copy(Kokkos::subview(s_.force, fault_.element, 0), nan);
  }
  if (probe_) probe_(effect);
}

template <class ExecSpace>
auto Simulation<ExecSpace>::make_bend_loop_drive(const ActionSpec& a) const -> BendLoopDrive {
  const TubeLayout& t = host_.tubes.at(a.tube);
  const TubeParams& p = host_.types.at(t.type);
  BendLoopDrive d;
  d.first = t.first;
  d.count = t.count;
  d.spacing = p.spacing;
  d.center = {t.center[0], t.center[1], t.center[2]};
  d.frame = {t.frame[0], t.frame[1], t.frame[2], t.frame[3]};
  const double contour = (t.count - 1) * p.spacing;
  if (a.overlap >= contour)
    throw SceneError(scene_.source, "stage.action.overlap",
                     "the overlap (" + std::to_string(a.overlap) + " A) must be shorter than the tube (" +
                         std::to_string(contour) + " A)");
  d.kappa_final = 2.0 * M_PI / (contour - a.overlap);
  d.rise_final = a.layer_gap / (2.0 * M_PI);
  if (d.rise_final * d.kappa_final >= 1.0)
    throw SceneError(scene_.source, "stage.action.layer_gap", "too large for the loop radius");
  return d;
}

template <class ExecSpace>
auto Simulation<ExecSpace>::upload() -> void {
  s_ = allocate_state<ExecSpace>(host_.n, static_cast<int>(host_.bonds.size()));
  auto x = Kokkos::create_mirror_view(s_.x);
  auto v = Kokkos::create_mirror_view(s_.v);
  auto w = Kokkos::create_mirror_view(s_.omega);
  auto q = Kokkos::create_mirror_view(s_.q);
  auto mass = Kokkos::create_mirror_view(s_.mass);
  auto inertia = Kokkos::create_mirror_view(s_.inertia);
  auto radius = Kokkos::create_mirror_view(s_.radius);
  auto tube = Kokkos::create_mirror_view(s_.tube);
  auto index = Kokkos::create_mirror_view(s_.index);
  for (int i = 0; i < host_.n; ++i) {
    for (int c = 0; c < 3; ++c) {
      x(i, c) = host_.x[3 * i + c];
      v(i, c) = host_.v[3 * i + c];
      w(i, c) = host_.omega[3 * i + c];
    }
    for (int c = 0; c < 4; ++c) q(i, c) = host_.q[4 * i + c];
    mass(i) = host_.mass[i];
    inertia(i) = host_.inertia[i];
    radius(i) = host_.radius[i];
    tube(i) = host_.tube[i];
    index(i) = host_.index[i];
  }
  Kokkos::deep_copy(s_.x, x);
  Kokkos::deep_copy(s_.v, v);
  Kokkos::deep_copy(s_.omega, w);
  Kokkos::deep_copy(s_.q, q);
  Kokkos::deep_copy(s_.mass, mass);
  Kokkos::deep_copy(s_.inertia, inertia);
  Kokkos::deep_copy(s_.radius, radius);
  Kokkos::deep_copy(s_.tube, tube);
  Kokkos::deep_copy(s_.index, index);

  const int nb = s_.n_bonds;
  auto ends = Kokkos::create_mirror_view(s_.bond_ends);
  auto stiff = Kokkos::create_mirror_view(s_.bond_stiffness);
  std::vector<int> deg(host_.n + 1, 0);
  for (int b = 0; b < nb; ++b) {
    const auto& p = host_.types.at(host_.tubes.at(host_.bond_tube[b]).type);
    ends(b, 0) = host_.bonds[b][0];
    ends(b, 1) = host_.bonds[b][1];
    stiff(b, 0) = p.kn * p.area;
    stiff(b, 1) = p.ks * p.area;
    stiff(b, 2) = p.ks * p.polar_inertia;
    stiff(b, 3) = p.kn * p.bend_inertia;
    ++deg[host_.bonds[b][0] + 1];
    ++deg[host_.bonds[b][1] + 1];
  }
  for (int i = 0; i < host_.n; ++i) deg[i + 1] += deg[i];
  auto offs = Kokkos::create_mirror_view(s_.incidence_offsets);
  auto inc = Kokkos::create_mirror_view(s_.incidence);
  std::vector<int> fill(deg.begin(), deg.end() - 1);
  for (int i = 0; i <= host_.n; ++i) offs(i) = deg[i];
  for (int b = 0; b < nb; ++b) {
    inc(fill[host_.bonds[b][0]]++) = 2 * b + 0;
    inc(fill[host_.bonds[b][1]]++) = 2 * b + 1;
  }
  Kokkos::deep_copy(s_.bond_ends, ends);
  Kokkos::deep_copy(s_.bond_stiffness, stiff);
  Kokkos::deep_copy(s_.incidence_offsets, offs);
  Kokkos::deep_copy(s_.incidence, inc);
  // chain neighbours, fragments and chain positions from the bonds (kernels/chain_topology.hpp)
  set_chain_topology(s_, chain_topology(host_.n, host_.bonds, host_.tube));
  s_.box = simulation_box(scene_, host_);  // before any stage forms bonds or lists
}


// Each backend's Simulation is compiled once, in src/run/backend_<name>.cpp;
// every other file (the tests above all) only declares it. Otherwise each test
// recompiled the whole time loop and its kernels for every backend: most of a
// build's time, and with nvcc most of a CUDA build's.
#ifndef CNTDEM_SIMULATION_INSTANTIATION
extern template class Simulation<Kokkos::Serial>;
extern template class Simulation<Kokkos::OpenMP>;
#if defined(KOKKOS_ENABLE_CUDA)
extern template class Simulation<Kokkos::Cuda>;
#endif
#endif

}  // namespace cntdem
