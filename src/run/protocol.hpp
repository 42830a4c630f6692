#pragma once
// The run protocol: the scene's stages one after another, each with its loads
// and prescribed motions (group actions, the bend-loop drive), its damping,
// its method (dynamics or FIRE) and its stop criterion. The step loop asks it
// for the stage's loads after the forces and for its drives before the move.
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "bend_loop_drive.hpp"
#include "damping.hpp"
#include "fire.hpp"
#include "group_actions.hpp"
#include "run/kernel_timers.hpp"
#include "scene/scene.hpp"
#include "system/host_system.hpp"

namespace cntdem {

// The kernel's kind of a group action (kernels/group_actions.hpp).
inline ActionKind group_action_kind(ActionType t) {
  switch (t) {
    case ActionType::Fix: return ActionKind::Fix;
    case ActionType::Velocity: return ActionKind::Velocity;
    case ActionType::AngularVelocity: return ActionKind::AngularVelocity;
    case ActionType::Force: return ActionKind::Force;
    case ActionType::Moment: return ActionKind::Moment;
    case ActionType::BendLoop: break;   // a drive of its own (kernels/bend_loop_drive.hpp)
    case ActionType::DeformBox: break;  // moves the box, not a group (Simulation::deform_box)
  }
  throw std::logic_error("group_action_kind: not a group action");
}

template <class ExecSpace>
class Protocol {
 public:
  using S = SystemState<ExecSpace>;

  Protocol(const Scene& scene, const HostSystem& host) : scene_(scene), host_(host) { set_damping(-1, -1); }

  // Enters a stage at `step`: its actions, drives and damping.
  void begin(const StageSpec& st, long step) {
    stage_ = &st;
    index_ = -1;
    for (std::size_t k = 0; k < scene_.stages.size(); ++k)
      if (&scene_.stages[k] == &st) index_ = static_cast<int>(k);
    start_ = step;
    set_damping(st.local_alpha, st.viscous_rate);
    if (minimizing()) damping_ = Damping{}, damped_ = false;  // FIRE steers the velocities itself
    actions_.clear();
    drives_.clear();
    box_action_ = nullptr;
    for (const auto& a : st.actions) {
      if (a.type == ActionType::BendLoop) {
        drives_.push_back(bend_loop_drive(a));
        continue;
      }
      if (a.type == ActionType::DeformBox) {  // applied by the simulation, which owns the box
        box_action_ = &a;
        continue;
      }
      const GroupSpec* g = scene_.group(a.group);
      GroupAction ga;
      ga.first = host_.tubes.at(g->tube).first + g->first;
      ga.count = g->last - g->first + 1;
      ga.value = {a.value[0], a.value[1], a.value[2]};
      ga.kind = group_action_kind(a.type);
      ga.fix_mask = held_dofs(a);
      actions_.push_back({ga, a.ramp});
    }
  }

  const StageSpec* stage() const { return stage_; }
  // The stage's deform_box action, if any.
  const ActionSpec* box_deformation() const { return box_action_; }
  // Its engineering strain (relative to the box at the stage's start) after the move of `step`.
  double box_strain(long step, double dt) const {
    const ActionSpec& a = *box_action_;
    if (a.strain_rate != 0) return a.strain_rate * static_cast<double>(step - start_ + 1) * dt;
    return a.strain * progress(step, 1);
  }
  int stage_index() const { return index_; }
  long stage_start() const { return start_; }
  void set_stage_start(long s) { start_ = s; }
  bool minimizing() const { return stage_ && stage_->method == StageMethod::Fire; }
  const Damping& damping() const { return damping_; }
  bool damped() const { return damped_; }

  // Progress in [0,1] of the current stage at `step` + `ahead`.
  double progress(long step, long ahead) const {
    if (!stage_) return 1.0;
    const double p = static_cast<double>(step - start_ + ahead) / static_cast<double>(stage_->steps);
    return p < 0 ? 0 : (p > 1 ? 1 : p);
  }

  // The stage's group actions, after the forces of `step`; false when there is no stage.
  bool apply_loads(const S& s, long step, KernelTimers& timers) const {
    if (!stage_) return false;
    const double frac = progress(step, 1);
    for (const auto& action : actions_)  // (lambdas capture no structured bindings before C++20)
      timers.time("actions::group", [&] { apply_group_action(s, action.first, ramp_factor(action.second, frac)); });
    return true;
  }
  // The stage's drives, before the move of `step`; false when there are none.
  bool apply_drives(const S& s, long step, double dt, KernelTimers& timers) const {
    if (!stage_ || drives_.empty()) return false;
    const double lam = smooth_ramp(progress(step, 1));
    for (const auto& d : drives_) timers.time("actions::bend_loop", [&] { d.apply(s, lam, dt); });
    return true;
  }

  // A FIRE stage's controller: steps in units of the undamped critical step.
  FireController fire_controller(double dt, double dt_undamped) const {
    const auto& f = stage_->fire;
    FireParams fp;
    fp.dt_max = f.dt_max;
    fp.dt_start = f.dt_start > 0 ? f.dt_start : std::min(dt / dt_undamped, fp.dt_max);
    fp.dt_min = std::min(f.dt_min, fp.dt_start);
    fp.alpha_start = f.alpha_start;
    fp.f_alpha = f.f_alpha;
    fp.f_inc = f.f_inc;
    fp.f_dec = f.f_dec;
    fp.n_delay = f.n_delay;
    return FireController(fp, dt_undamped);
  }

  // The stop criterion: a relaxation stage ends once its largest residual
  // force (a torque as force at the element radius) is below its tolerance.
  bool relaxed(long k, double residual, long free_elements) const {
    return stage_ && stage_->until_max_force > 0 && k >= stage_->min_steps && residual < stage_->until_max_force &&
           free_elements > 0;
  }

  // Checks every stage's actions now, so that a bad one is refused before the
  // run starts (and before any output is written), not when its stage begins.
  void validate() const {
    for (const auto& st : scene_.stages)
      for (const auto& a : st.actions)
        if (a.type == ActionType::BendLoop) bend_loop_drive(a);
  }

  // The largest applied load of the stage against a natural scale of the
  // tube (guard_speed, guard_spin: the stability guard's limits), for the
  // advice after the guard tripped within the critical step; "" when none.
  std::string largest_load(double guard_speed, double guard_spin, double* ratio_out) const {
    const TubeParams& p = host_.types.at(0);
    const double force_scale = p.youngs * p.area;  // stretches a bond by its own length
    std::string worst;
    double worst_ratio = 0;
    if (stage_)
      for (const auto& a : stage_->actions) {
        const GroupSpec* g = scene_.group(a.group);
        if (!g || !action_info(a.type).has_value) continue;
        const double mag = std::sqrt(a.value[0] * a.value[0] + a.value[1] * a.value[1] + a.value[2] * a.value[2]);
        const double per_element = mag / std::max(1, g->last - g->first + 1);
        double ratio = 0;
        std::string unit;
        char num[96];
        if (a.type == ActionType::Force) {
          ratio = per_element / force_scale, unit = "eV/A per element";
          std::snprintf(num, sizeof num, "E A = %.3g eV/A, the force that stretches a bond by its own length",
                        force_scale);
        } else if (a.type == ActionType::Moment) {
          ratio = per_element / (force_scale * p.radius), unit = "eV per element";
          std::snprintf(num, sizeof num, "E A R = %.3g eV", force_scale * p.radius);
        } else if (a.type == ActionType::Velocity) {
          ratio = mag / guard_speed, unit = "A/ps";
          std::snprintf(num, sizeof num, "the guard's %.3g A/ps", guard_speed);
        } else {
          ratio = mag / guard_spin, unit = "rad/ps";
          std::snprintf(num, sizeof num, "the guard's %.3g rad/ps", guard_spin);
        }
        if (ratio > worst_ratio) {
          char line[400];
          std::snprintf(line, sizeof line, "the %s on group '%s' (%.3g %s, %.3g x %s)", name_of(a.type),
                        a.group.c_str(), action_info(a.type).load ? per_element : mag, unit.c_str(), ratio, num);
          worst = line, worst_ratio = ratio;
        }
      }
    *ratio_out = worst_ratio;
    return worst;
  }

 private:
  // The scene's damping, or a stage's override (values >= 0).
  void set_damping(double local_alpha, double viscous_rate) {
    damping_.local_alpha =
        scene_.has("local_damping") ? (local_alpha >= 0 ? local_alpha : scene_.damping.local_alpha) : 0.0;
    damping_.viscous_rate =
        scene_.has("viscous_damping") ? (viscous_rate >= 0 ? viscous_rate : scene_.damping.viscous_rate) : 0.0;
    damped_ = damping_.local_alpha > 0 || damping_.viscous_rate > 0;
  }

  BendLoopDrive bend_loop_drive(const ActionSpec& a) const {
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

  const Scene& scene_;
  const HostSystem& host_;
  const ActionSpec* box_action_ = nullptr;
  const StageSpec* stage_ = nullptr;
  int index_ = -1;
  long start_ = 0;
  Damping damping_;
  bool damped_ = false;
  std::vector<std::pair<GroupAction, Ramp>> actions_;
  std::vector<BendLoopDrive> drives_;
};

}  // namespace cntdem
