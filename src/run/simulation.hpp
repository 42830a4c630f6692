#pragma once
// One simulation on one execution space: the element state in Views, the
// pipeline of force stages the scene asked for, the stage protocol (loads,
// drives, stop criteria) and the time integration (leapfrog, velocity Verlet,
// or FIRE minimisation in a stage that asks for it).
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "bend_loop_drive.hpp"
#include "build/host_system.hpp"
#include "run/box_setup.hpp"
#include "fire.hpp"
#include "group_actions.hpp"
#include "leapfrog.hpp"
#include "observables.hpp"
#include "run/force_stages.hpp"
#include "run/kernel_timers.hpp"
#include "run/precision_policy.hpp"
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
  double bond_energy = 0, vdw_energy = 0;
  Observables obs;
  double torque_scale = 0;  // 1/R: counts a residual torque M as a force M/R
  double kinetic() const { return obs.kinetic_translational + obs.kinetic_rotational; }
  // The stop criterion of relaxation stages: the largest unbalanced force or
  // torque (as force at the element radius) on a free element, eV/A.
  double residual() const { return std::max(obs.max_residual_force, obs.max_residual_torque * torque_scale); }
  double potential() const { return bond_energy + vdw_energy; }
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

  Simulation(const Scene& scene, const HostSystem& host)
      : scene_(scene), host_(host), dt_(choose_time_step(scene, host)) {
    upload();
    const bool mixed = scene.precision.forces == "mixed";
    if (scene.has("bonds") && s_.n_bonds > 0) {
      if (scene.bonds.formulation == "total")
        stages_.push_back(std::make_unique<TotalBondStage<ExecSpace>>(s_, mixed));
      else
        stages_.push_back(std::make_unique<BondStage<ExecSpace>>(s_, mixed));
    }
    velocity_verlet_ = scene.time.integrator == "velocity_verlet";
    if (scene.has("vdw")) {
      const TubeParams& p = host.types.at(0);
      auto v = std::make_unique<VdwStage<ExecSpace>>(s_, scene, p, vdw_neighbor_params(scene, p));
      vdw_ = v.get();
      stages_.push_back(std::move(v));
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
  }

  double dt() const { return dt_; }
  long step_count() const { return step_; }
  double time() const { return time_; }
  const S& state() const { return s_; }
  const KernelTimers& timers() const { return timers_; }
  const Scene& scene() const { return scene_; }
  const HostSystem& host() const { return host_; }
  const VdwStage<ExecSpace>* vdw() const { return vdw_; }
  // The bond stage (either formulation), or null when the scene has no bonds.
  const ForceStage<ExecSpace>* bonds() const {
    for (const auto& st : stages_)
      if (st->label() == "bonds") return st.get();
    return nullptr;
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
  void begin_stage(const StageSpec& st) {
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
        const TubeLayout& t = host_.tubes.at(a.tube);
        const TubeParams& p = host_.types.at(t.type);
        BendLoopDrive d;
        d.first = t.first;
        d.count = t.count;
        d.spacing = p.spacing;
        d.center = {t.center[0], t.center[1], t.center[2]};
        d.frame = {t.frame[0], t.frame[1], t.frame[2], t.frame[3]};
        const double contour = (t.count - 1) * p.spacing;
        if (a.overlap >= contour) throw SceneError(scene_.source, "stage.action.overlap", "must be shorter than the tube");
        d.kappa_final = 2.0 * M_PI / (contour - a.overlap);
        d.rise_final = a.layer_gap / (2.0 * M_PI);
        if (d.rise_final * d.kappa_final >= 1.0)
          throw SceneError(scene_.source, "stage.action.layer_gap", "too large for the loop radius");
        drives_.push_back(d);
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

  // Forces at the current positions; kept separate from the update so that
  // thermo and frames see x(t) and F(t) together.
  // Incremental bonds integrate the motion since the last call (the velocities
  // in the state times the step that moved it), so forces are computed at most
  // once per step. After a velocity Verlet drift this also closes the step
  // with the second half kick, so velocities are at full steps from here on.
  void compute_forces() {
    if (forces_step_ == step_) return;
    forces_step_ = step_;
    timers_.time("clear_forces", [&] { clear_forces(s_); });
    for (auto& st : stages_) st->compute(s_, last_move_dt_, timers_);
    if (stage_) {
      const double frac = stage_progress(1);
      for (const auto& action : actions_)  // (lambdas capture no structured bindings before C++20)
        timers_.time("actions::group", [&] { apply_group_action(s_, action.first, ramp_factor(action.second, frac)); });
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
    }
  }

  // Drives, then the position update; advances the clock.
  void advance() {
    if (stage_) {
      const double lam = smooth_ramp(stage_progress(1));
      for (const auto& d : drives_) timers_.time("actions::bend_loop", [&] { d.apply(s_, lam, dt_); });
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
    ++step_;
    time_ = step_ * dt_;  // no accumulated round-off
  }

  void step() {
    compute_forces();
    advance();
  }

  Thermo thermo() {
    Thermo t;
    t.step = step_;
    t.time = time_;
    for (const auto& st : stages_) {
      if (st->label() == "bonds") t.bond_energy = st->energy();
      if (st->label() == "vdw") t.vdw_energy = st->energy();
    }
    t.obs = measure(s_);
    t.torque_scale = torque_scale_;
    return t;
  }

  // Throws InstabilityError when an element outruns the stability guard,
  // NonFiniteError naming the first bad element when the state is not finite.
  void check_health() {
    check_stability();
    const int bad = first_non_finite(s_);
    if (bad >= 0)
      throw NonFiniteError(bad, step_,
                           "non-finite state at step " + std::to_string(step_) + ", element " + std::to_string(bad) +
                               " (tube " + std::to_string(host_.tube[bad]) + ", index " + std::to_string(host_.index[bad]) +
                               "); effects in the pipeline: " + join(pipeline()));
    if (vdw_) vdw_->check();
  }

  HostState download() const {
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

  // The stability guard (kernels/stability_guard.hpp): the update kernels
  // freeze any element whose free velocity reaches a bond length, or whose
  // spin a radian, per critical step; an unstable integration crosses that
  // long before inf/NaN. Here the record is read and the run stopped.
  void check_stability() {
    GuardTrip trip;
    timers_.time("observe::stability_guard", [&] { trip = first_trip(guard_); });
    if (trip.step < 0) return;
    const int e = trip.element;
    // (the failure path: whole mirrors, no strided device subviews)
    auto v = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s_.v);
    auto w = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s_.omega);
    const double speed = std::sqrt(v(e, 0) * v(e, 0) + v(e, 1) * v(e, 1) + v(e, 2) * v(e, 2));
    const double spin = std::sqrt(w(e, 0) * w(e, 0) + w(e, 1) * w(e, 1) + w(e, 2) * w(e, 2));
    const double dtc = critical_time_step(host_, scene_);
    char buf[640];
    std::snprintf(buf, sizeof buf,
                  "unstable integration at step %ld: element %d (tube %d, index %d) reached %.3g A/ps and %.3g rad/ps, "
                  "beyond one bond length (%.3g A/ps) or one radian (%.3g rad/ps) per critical time step; dt = %.4g fs "
                  "is %.3g x the critical step %.4g fs%s. Use a smaller dt or 'safety'.",
                  trip.step, e, host_.tube[e], host_.index[e], speed, spin, guard_speed_, guard_spin_, dt_ * 1e3,
                  dt_ / dtc, dtc * 1e3, fire_active_ ? " (in a FIRE stage)" : "");
    throw InstabilityError(e, trip.step, buf);
  }

  // Progress in [0,1] of the current stage after `ahead` more steps.
  double stage_progress(long ahead) const {
    if (!stage_) return 1.0;
    const double p = static_cast<double>(step_ - stage_start_ + ahead) / static_cast<double>(stage_->steps);
    return p < 0 ? 0 : (p > 1 ? 1 : p);
  }

 private:
  // The scene's damping, or a stage's override (values >= 0).
  void set_damping(double local_alpha, double viscous_rate) {
    damping_.local_alpha = scene_.has("local_damping") ? (local_alpha >= 0 ? local_alpha : scene_.damping.local_alpha) : 0.0;
    damping_.viscous_rate =
        scene_.has("viscous_damping") ? (viscous_rate >= 0 ? viscous_rate : scene_.damping.viscous_rate) : 0.0;
    damped_ = damping_.local_alpha > 0 || damping_.viscous_rate > 0;
  }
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

  void upload() {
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
    s_.box = simulation_box(scene_, host_);  // before any stage forms bonds or lists
  }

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
};

}  // namespace cntdem
