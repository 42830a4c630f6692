#pragma once
// One simulation on one execution space, the core of a run: the element
// state in Views (uploaded by system/device_upload.hpp), the pipeline of the
// effects the scene asked for, the protocol (run/protocol.hpp: stages, loads,
// drives, stop criteria), the integrators (run/integrators.hpp) and the step
// itself. Checkpoints, restarts and the NaN trap: run/simulation_recovery.hpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "effects/effect_catalog.hpp"
#include "io/checkpoint_file.hpp"
#include "observables.hpp"
#include "run/fault_injection.hpp"
#include "params/constants.hpp"
#include "run/force_stage.hpp"
#include "run/force_stage_factory.hpp"
#include "run/integrators.hpp"
#include "run/kernel_timers.hpp"
#include "run/precision_policy.hpp"
#include "run/protocol.hpp"
#include "run/state_registry.hpp"
#include "scene/scene.hpp"
#include "stability_guard.hpp"
#include "system/device_upload.hpp"
#include "system/host_system.hpp"

namespace cntdem {

// Energies and health at one step, measured between the force evaluation and
// the position update (x and F at time t; velocities at t - dt/2 for leapfrog,
// at t for velocity Verlet).

struct Thermo {
  long step = 0;
  double time = 0;                                       // ps
  std::vector<std::pair<std::string, double>> energies;  // the pipeline's energy terms, in its order ("bond", "vdw")
  std::vector<ThermoExtra> extras;                       // after the energies' columns (the stress, when asked for)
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
  std::vector<int> vdw_choice_count;  // per element, when vdW runs
};

// An error at one element and step of a run.
class ElementError : public std::runtime_error {
 public:
  ElementError(int element, long step, const std::string& what)
      : std::runtime_error(what), element_(element), step_(step) {}
  int element() const { return element_; }
  long step() const { return step_; }

 private:
  int element_;
  long step_;
};

// Raised when the state stops being finite; names the element and step.
class NonFiniteError : public ElementError {
 public:
  using ElementError::ElementError;
};

// Raised by the stability guard: an element moves faster than any stable run
// can (see kernels/stability_guard.hpp); names the element and step.
class InstabilityError : public ElementError {
 public:
  using ElementError::ElementError;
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
  const Protocol<ExecSpace>& protocol() const { return protocol_; }
  const VdwStage<ExecSpace>* vdw() const { return vdw_; }
  // The bond stage (either formulation), or null when the scene has no bonds.
  const ForceStage<ExecSpace>* bonds() const { return bonds_; }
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
    if (stress_on_) t.extras = stress_extras(Tensor3{});
    for (int c = 0; c < 3; ++c)
      if (stress_on_ && s_.box.periodic[c]) t.extras.push_back({std::string("box_") + "xyz"[c], "A", 0.0});
    for (const auto& st : stages_)
      for (const auto& x : st->thermo_extras(s_, false)) t.extras.push_back(x);
    return t;
  }
  // The virial stress of the whole system at the last force evaluation,
  // sigma = -(sum m v v + W) / V with W = -dE/d(eps) of every effect
  // (kernels/virial.hpp), eV/A^3, tension positive; its symmetric part
  // (the bonds' couples make W slightly asymmetric). Needs the stress on.
  Tensor3 stress() const;
  bool stress_on() const { return stress_on_; }
  // Strains the box after a move (the stage's deform_box; public only because
  // nvcc accepts no device lambda in a private member function).
  void deform_box(const ActionSpec& a);
  // Whether the current stage strains the box (deform_box).
  bool protocol_box_deformation() const { return protocol_.box_deformation() != nullptr; }
  double box_volume() const;
  bool minimizing() const { return integrator_ == &fire_; }
  const FireController& fire() const { return fire_.controller(); }
  std::vector<std::string> pipeline() const {
    std::vector<std::string> out;
    for (const auto& st : stages_) out.push_back(st->label());
    return out;
  }

  // Enter a protocol stage: drop the previous stage's constraints, set up its
  // loads, drives, damping and integrator.
  void begin_stage(const StageSpec& st);

  // One step of the algorithm. The two halves are separate so that thermo
  // and frames see x(t) and F(t) together, between them.
  void step() {
    compute_forces();
    advance();
  }
  // Forces and torques at x(t): every effect of the pipeline, then the
  // stage's loads; then the integrator closes the step where its scheme
  // needs the new forces (velocity Verlet's second half kick). At most once
  // per step: incremental bonds integrate the motion since the last call.
  void compute_forces() {
    if (forces_step_ == step_) return;
    forces_step_ = step_;
    const StepContext ctx = context();
    run_hook(&ForceStage<ExecSpace>::before_forces, ctx);
    if (!first_stage_clears_) timers_.time("clear_forces", [&] { clear_forces(s_); });
    for (auto& st : stages_) {
      st->compute(s_, ctx, timers_);
      after_effect(st->label());
    }
    if (protocol_.apply_loads(s_, step_, timers_)) after_effect("actions");
    run_hook(&ForceStage<ExecSpace>::after_forces, ctx);
    follow_topology();
    if (dynamics_->close(s_, integration())) after_effect("integration");
  }
  // x(t) -> x(t + dt): the stage's drives, the integrator's move, the
  // effects' end-of-step work; advances the clock.
  void advance() {
    if (protocol_.apply_drives(s_, step_, dt_, timers_)) after_effect("actions");
    // the move measures the motion watch; whatever moves the elements after it (a box strain,
    // an injected fault, an end-of-step hook) makes the measure invalid
    last_move_dt_ = integrator_->move(s_, integration(watch_));
    if (watch_) watch_->valid_for_step = step_ + 1;
    after_effect("integration");
    for (int c = 0; c < 3; ++c) box_remap_(c) = 0;
    if (protocol_.box_deformation()) deform_box(*protocol_.box_deformation());
    if (run_hook(&ForceStage<ExecSpace>::end_of_step, context())) forget_motion();
    ++step_;
    time_ = step_ * dt_;  // no accumulated round-off
  }

  Thermo thermo();

  // The effects' events since the last call (run/force_stage.hpp take_notes).
  std::vector<std::string> take_notes() {
    std::vector<std::string> out;
    for (auto& st : stages_)
      for (auto& n : st->take_notes()) out.push_back(std::move(n));
    return out;
  }

  // Throws InstabilityError when an element outruns the stability guard,
  // NonFiniteError naming the first bad element when the state is not finite.
  void check_health();

  HostState download() const;

  // The stability guard (kernels/stability_guard.hpp): the update kernels
  // freeze any element whose free velocity reaches a bond length, or whose
  // spin a radian, per critical step; an unstable integration crosses that
  // long before inf/NaN. Here the record is read and the run stopped.
  void check_stability();

  // Whether the move measures the neighbour list's motion watch (on by default; off, the rebuild
  // check measures the positions itself: a test compares the two).
  void measure_motion(bool on) {
    forget_motion();
    watch_ = on ? found_watch_ : nullptr;
  }

  // Checks every stage's actions now, so that a bad one is refused before the
  // run starts (and before any output is written), not when its stage begins.
  void validate_protocol() const { protocol_.validate(); }

  // Progress in [0,1] of the current stage after `ahead` more steps.
  double stage_progress(long ahead) const { return protocol_.progress(step_, ahead); }

  // ---- checkpoint, restart and the NaN trap (run/simulation_recovery.hpp) ----
  // A checkpoint is taken at the start of a step (after advance(), before
  // compute_forces()): the incremental bond memory has not yet absorbed the
  // step's motion, so a restart recomputes the step's forces exactly.
  using Registry = StateRegistry<ExecSpace>;

  bool at_step_start() const { return forces_step_ != step_; }
  int stage_index() const { return protocol_.stage_index(); }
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
    long step = -1;  // the step whose effect produced it
    int element = -1;
    std::string effect;       // bonds, vdw, actions, integration, ... or "restored state"
    std::string what;         // "non-finite value" or "stability limit exceeded" (the guard froze the element)
    std::string error;        // an exception the replay met instead
    long replayed_from = -1;  // the good state the replay started from
  };

  // Replays from the last good state to `detected_step` (re-applying any
  // injected fault), checking every element after every effect; returns the
  // first effect whose output is not finite (or trips the stability guard).
  // Runs are deterministic, so the replay meets the same values. Leaves the
  // simulation in the replayed state.
  NonFiniteOrigin trace_non_finite(long detected_step);

  // Test hook: poison one element right after an effect at a step.
  void inject_fault(const FaultInjection& f) {
    if (f.armed() && (f.element < 0 || f.element >= s_.n))
      throw std::invalid_argument("inject_fault: element " + std::to_string(f.element) + " out of range");
    fault_ = f;
  }

 private:
  StepContext context() const {
    return {step_,
            time_,
            dt_,
            last_move_dt_,
            {box_remap_(0), box_remap_(1), box_remap_(2)},
            protocol_.stage_index(),
            protocol_.progress(step_, 0)};
  }
  IntegrationContext<ExecSpace> integration(MotionWatch<ExecSpace>* watch = nullptr) {
    guard_.step = step_;
    return {dt_, protocol_.damping(), protocol_.damped(), &guard_, &timers_, watch};
  }
  // The positions changed after the move measured them: the next rebuild check measures afresh.
  void forget_motion() {
    if (watch_) watch_->valid_for_step = -1;
  }
  // An effect's work at a point of the step other than its forces; true when any acted.
  template <class Hook>
  bool run_hook(Hook hook, const StepContext& ctx) {
    bool acted = false;
    for (auto& st : stages_)
      if (((*st).*hook)(s_, ctx, timers_)) {
        after_effect(st->label());
        acted = true;
      }
    return acted;
  }
  // Bonds broke (fracture): the chain topology follows the intact bonds, and
  // every stage hears of it (the vdW list rebuilds with the new exclusions).
  void follow_topology() {
    bool changed = false;
    for (auto& st : stages_) changed = st->take_topology_change() || changed;
    if (!changed) return;
    recompute_topology();
    for (auto& st : stages_) st->after_topology_change(s_);
  }
  void recompute_topology() {
    auto intact = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s_.bond_intact);
    recompute_chain_topology(s_, std::vector<unsigned char>(intact.data(), intact.data() + s_.n_bonds));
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
  // What to change after the stability guard tripped: the time step, or the
  // stage's loads when the step is within the critical one.
  std::string instability_advice(double dt_critical) const;

  // ---- checkpoint, restart and the NaN trap: internals ----------------------
  struct Clock {
    long step = 0;
    int stage_index = -1;
    long stage_start = 0;
    double last_move_dt = 0;     // the step of the last position update (0 before any)
    bool pending_close = false;  // velocity Verlet: the drift awaits its closing half kick
    FireController::State fire;  // a FIRE stage's controller
  };
  struct StageEntry {
    long step;
    int stage;
    bool after_compute;  // entered after this step's forces were computed (early stop of the previous stage)
  };
  Clock clock() const {
    return {step_,         protocol_.stage_index(),    protocol_.stage_start(),
            last_move_dt_, velocity_verlet_.pending(), fire_.controller().state()};
  }
  static std::vector<std::pair<std::string, double>> integrator_values(const Clock& k);
  static Clock clock_from(const io::CheckpointData& c, const std::string& file);
  void register_state();
  io::CheckpointData checkpoint_of(typename Registry::Copy c, const Clock& k) const;
  // State from a checkpoint's arrays (Copy::Live) or a device copy, then the
  // clock and the stage's actions; stages redo what depends on their state.
  void restore_from(const io::CheckpointData& c, typename Registry::Copy from, const Clock& k, const std::string& file);
  void note_stage_entry();
  // During a replay: enter the stages the run entered at this step.
  void enter_recorded_stages(bool after_compute);
  void after_effect(const std::string& effect);

  // the core: state, pipeline, protocol, integrators, clock
  const Scene& scene_;
  const HostSystem& host_;
  S s_;
  double dt_;
  long step_ = 0;
  double time_ = 0;
  long forces_step_ = -1;
  bool first_stage_clears_ = false;  // the first stage writes every force (no clearing kernel)
  bool stress_on_ = false;           // [output] stress, or a stage that deforms the box
  // The box's periodic edges now and at the current stage's start (deform_box
  // strains from there): checkpointed, and copied into s_.box after a restore.
  Kokkos::View<double*, Kokkos::HostSpace> box_state_{"cntdem::box_state", 6};
  // the last move's affine remap per axis, 1 - L_old/L_new (StepContext::remap); 0 without one
  Kokkos::View<double*, Kokkos::HostSpace> box_remap_{"cntdem::box_remap", 3};

  static std::vector<ThermoExtra> stress_extras(const Tensor3& sigma);
  double last_move_dt_ = 0;  // the step of the last position update (0 before any)
  std::vector<std::unique_ptr<ForceStage<ExecSpace>>> stages_;
  const ForceStage<ExecSpace>* bonds_ = nullptr;
  VdwStage<ExecSpace>* vdw_ = nullptr;
  Protocol<ExecSpace> protocol_;
  LeapfrogIntegrator<ExecSpace> leapfrog_;
  VelocityVerletIntegrator<ExecSpace> velocity_verlet_;
  FireIntegrator<ExecSpace> fire_;
  TimeIntegrator<ExecSpace>* dynamics_ = nullptr;    // the scene's integrator for dynamics stages
  TimeIntegrator<ExecSpace>* integrator_ = nullptr;  // the current stage's (dynamics_ or &fire_)
  double dt_undamped_ = 0;                           // critical step without damping, ps
  double guard_speed_ = 0, guard_spin_ = 0;          // stability guard limits, A/ps and rad/ps
  StabilityGuard<ExecSpace> guard_;
  MotionWatch<ExecSpace>* watch_ = nullptr;        // the vdW list's, owned by its stage (see advance())
  MotionWatch<ExecSpace>* found_watch_ = nullptr;  // the same, while measure_motion(false) switches it off
  double torque_scale_ = 0;
  KernelTimers timers_;
  // checkpoint, restart and the NaN trap
  Registry registry_;
  std::vector<StageEntry> stage_entries_;
  Clock pending_clock_, good_clock_;
  bool has_pending_ = false, has_good_ = false;
  bool restoring_ = false, replaying_ = false;
  FaultInjection fault_;
  std::function<void(const std::string&)> probe_;
};

template <class ExecSpace>
Simulation<ExecSpace>::Simulation(const Scene& scene, const HostSystem& host)
    : scene_(scene),
      host_(host),
      s_(upload_system<ExecSpace>(scene, host)),
      dt_(choose_time_step(scene, host)),
      protocol_(scene, host) {
  if (scene.time.integrator == Integrator::VelocityVerlet)
    dynamics_ = &velocity_verlet_;
  else
    dynamics_ = &leapfrog_;
  integrator_ = dynamics_;
  // the pipeline: the scene's effects that run kernels of their own, in the
  // catalog's order (damping runs fused into the integrators, rippling inside the bonds' kernels)
  for (const auto& effect : effect_catalog()) {
    if (!effect.in_pipeline() || !scene.has(effect.name)) continue;
    auto st = make_force_stage(effect, s_, scene, host, stages_);
    if (!st) continue;
    if (auto* v = dynamic_cast<VdwStage<ExecSpace>*>(st.get())) vdw_ = v;
    if (effect.name == "bonds") bonds_ = st.get();
    stages_.push_back(std::move(st));
  }
  // the one stage that watches the motion (the vdW list), for the move to measure; with more
  // than one, none is measured and each checks for itself
  int watches = 0;
  for (auto& st : stages_)
    if (auto* w = st->motion_watch()) {
      watch_ = w;
      ++watches;
    }
  if (watches != 1) watch_ = nullptr;
  found_watch_ = watch_;
  first_stage_clears_ = !stages_.empty() && stages_.front()->take_first_write();
  double rmin = 1e300, spacing = 1e300;
  dt_undamped_ = 1e300;
  for (const auto& p : host.types) {
    rmin = std::min(rmin, p.radius);
    spacing = std::min(spacing, p.spacing);
    dt_undamped_ = std::min(dt_undamped_, p.dt_critical);
  }
  stress_on_ = scene.output.stress;
  if (stress_on_)
    for (auto& st : stages_) st->enable_virial();
  check_mixed_precision(scene, host, dt_, dt_undamped_);  // refuses what float laws cannot resolve
  torque_scale_ = 1.0 / rmin;
  guard_speed_ = spacing / dt_undamped_;
  guard_spin_ = 1.0 / dt_undamped_;
  guard_ = StabilityGuard<ExecSpace>(s_.n, guard_speed_, guard_spin_);
  register_state();
}

template <class ExecSpace>
auto Simulation<ExecSpace>::begin_stage(const StageSpec& st) -> void {
  protocol_.begin(st, step_);
  if (!restoring_)
    for (int c = 0; c < 3; ++c) box_state_(3 + c) = s_.box.length[c];
  note_stage_entry();
  if (protocol_.minimizing()) {
    fire_.controller() = protocol_.fire_controller(dt_, dt_undamped_);  // a fresh controller per stage
    integrator_ = &fire_;
  } else {
    integrator_ = dynamics_;
  }
  clear_dof_mask(s_);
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
  if (stress_on_) t.extras = stress_extras(stress());
  for (int c = 0; c < 3; ++c)
    if (stress_on_ && s_.box.periodic[c]) t.extras.push_back({std::string("box_") + "xyz"[c], "A", s_.box.length[c]});
  for (const auto& st : stages_)
    for (const auto& x : st->thermo_extras(s_, true)) t.extras.push_back(x);
  return t;
}

// The box edge after this step's move: L = L_start (1 + strain); with remap,
// every position moves affinely about the box's lower corner. Velocities are
// left as they are (a quasi-static deformation, the motion's own damping).
template <class ExecSpace>
auto Simulation<ExecSpace>::deform_box(const ActionSpec& a) -> void {
  const int c = static_cast<int>(a.axis);
  const double L = box_state_(3 + c) * (1.0 + protocol_.box_strain(step_, dt_));
  if (!(L > 0))
    throw std::runtime_error("deform_box: the box edge along " + std::string(name_of(a.axis)) + " would shrink to " +
                             std::to_string(L) + " A");
  forget_motion();  // the positions are remapped with the box
  const double ratio = L / s_.box.length[c], lo = s_.box.lo[c];
  if (a.remap == BoxRemap::Affine) {
    auto x = s_.x;
    timers_.time("actions::deform_box", [&] {
      Kokkos::parallel_for(
          "cntdem::actions::deform_box", Kokkos::RangePolicy<ExecSpace>(0, s_.n),
          KOKKOS_LAMBDA(const int i) { x(i, c) = lo + (x(i, c) - lo) * ratio; });
    });
    box_remap_(c) = 1.0 - 1.0 / ratio;
  }
  s_.box.length[c] = L;
  box_state_(c) = L;
  after_effect("actions");
}

template <class ExecSpace>
auto Simulation<ExecSpace>::box_volume() const -> double {
  double V = 1;
  for (int c = 0; c < 3; ++c) V *= s_.box.periodic[c] ? s_.box.length[c] : host_.box.hi[c] - host_.box.lo[c];
  return V;
}

template <class ExecSpace>
auto Simulation<ExecSpace>::stress() const -> Tensor3 {
  Tensor3 w;
  for (const auto& st : stages_) st->virial(s_, w);
  // the translational kinetic part, sum m v v
  Kokkos::View<double* [9], typename S::mem_space> k("cntdem::stress::kinetic", s_.n);
  auto v = s_.v;
  auto m = s_.mass;
  Kokkos::parallel_for(
      "cntdem::stress::kinetic", Kokkos::RangePolicy<ExecSpace>(0, s_.n), KOKKOS_LAMBDA(const int i) {
        const Vec3<double> vi{v(i, 0), v(i, 1), v(i, 2)};
        add_virial_row(k, i, vi * m(i), vi);
      });
  w += sum_virial_rows<ExecSpace>(k, "cntdem::stress::kinetic_sum");
  const double V = box_volume();
  Tensor3 sigma;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) sigma.v[3 * a + b] = -0.5 * (w.v[3 * a + b] + w.v[3 * b + a]) / V;
  return sigma;
}

template <class ExecSpace>
auto Simulation<ExecSpace>::stress_extras(const Tensor3& sigma) -> std::vector<ThermoExtra> {
  constexpr double GPa = constants::GPa_per_eV_A3;
  const char* names[6] = {"stress_xx", "stress_yy", "stress_zz", "stress_xy", "stress_xz", "stress_yz"};
  const int at[6] = {0, 4, 8, 1, 2, 5};
  std::vector<ThermoExtra> out;
  for (int k = 0; k < 6; ++k) out.push_back({names[k], "GPa", sigma.v[at[k]] * GPa});
  return out;
}

template <class ExecSpace>
auto Simulation<ExecSpace>::check_health() -> void {
  check_stability();
  const int bad = first_non_finite(s_);
  if (bad >= 0)
    throw NonFiniteError(bad, step_,
                         "non-finite state at step " + std::to_string(step_) + ", element " + std::to_string(bad) +
                             " (tube " + std::to_string(host_.tube[bad]) + ", index " +
                             std::to_string(host_.index[bad]) + "); effects in the pipeline: " + join(pipeline()));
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
                             "effects in the pipeline: " +
                             join(pipeline()));
  const double dtc = critical_time_step(host_, scene_);
  char buf[640];
  std::snprintf(buf, sizeof buf,
                "unstable integration at step %ld: element %d (tube %d, index %d) reached %.3g A/ps and %.3g rad/ps, "
                "beyond one bond length (%.3g A/ps) or one radian (%.3g rad/ps) per critical time step; dt = %.4g fs "
                "is %.3g x the critical step %.4g fs%s. ",
                trip.step, e, host_.tube[e], host_.index[e], speed, spin, guard_speed_, guard_spin_, dt_ * 1e3,
                dt_ / dtc, dtc * 1e3, minimizing() ? " (in a FIRE stage)" : "");
  throw InstabilityError(e, trip.step, buf + instability_advice(dtc));
}

template <class ExecSpace>
auto Simulation<ExecSpace>::instability_advice(double dtc) const -> std::string {
  if (dt_ > dtc * (1 + 1e-9)) return "Use a smaller dt or 'safety'.";
  // Within the critical step the integration is stable for the bonds as
  // they are, so the likely cause is a load no bond can hold: compare each
  // applied load per element with a natural scale of the tube.
  double worst_ratio = 0;
  const std::string worst = protocol_.largest_load(guard_speed_, guard_spin_, &worst_ratio);
  const StageSpec* stage = protocol_.stage();
  std::string advice = "dt is within the critical step, so a smaller dt is unlikely to help: ";
  if (worst.empty())
    return advice + "look for elements started overlapping or far too close, or initial velocities far too large.";
  return advice + "the largest load of stage '" + (stage ? stage->name : std::string()) + "' is " + worst +
         (worst_ratio > 0.01 ? "; reduce it, or ramp it in (ramp = \"linear\" or \"smooth\")."
                             : "; it is small, so look for elements started overlapping or far too close.");
}

}  // namespace cntdem

#include "run/simulation_recovery.hpp"

namespace cntdem {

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
