#pragma once
// Simulation's recovery: checkpoints (the state registry's arrays and the
// clock), restarts, and the NaN trap with its replay. Included by
// run/simulation.hpp after the class; not a header of its own.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "io/checkpoint_file.hpp"
#include "run/checkpoint_rules.hpp"

namespace cntdem {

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
    refuse("/run@step = " + std::to_string(c.step) + " does not lie in stage " + std::to_string(c.stage_index) +
           " (\"" + stage.name + "\", " + std::to_string(stage.steps) +
           " steps) starting at /run@stage_start = " + std::to_string(c.stage_start));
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
      if (v == 1 && scene.time.integrator != Integrator::VelocityVerlet)
        refuse(where + " = 1 (a velocity Verlet step awaiting its closing half kick), but this scene integrates with " +
               name_of(scene.time.integrator));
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
    if (!r.contains("start_time_ps") || !r["start_time_ps"].is_number() ||
        !std::isfinite(r["start_time_ps"].get<double>()))
      refuse(where + " has no finite field 'start_time_ps'");
    const StageSpec& st = scene.stages[k];
    if (r["name"] != st.name || r["method"] != name_of(st.method))
      refuse(where + " records stage \"" + r["name"].get<std::string>() + "\" (" + r["method"].get<std::string>() +
             "), but stage " + std::to_string(k) + " of this scene is \"" + st.name + "\" (" + name_of(st.method) +
             ")");
    const long first = r["first_step"].get<long>(), steps = r["steps"].get<long>();
    if (first < end || first > c.stage_start)
      refuse(where + ".first_step = " + std::to_string(first) + " is not in [" + std::to_string(end) +
             ", /run@stage_start = " + std::to_string(c.stage_start) +
             "] (after the previous stage, before the checkpoint's)");
    if (steps < 0 || steps > c.stage_start - first)
      refuse(where + ".steps = " + std::to_string(steps) + " is not in [0, " + std::to_string(c.stage_start - first) +
             "] (the stage ends by /run@stage_start = " + std::to_string(c.stage_start) + ")");
    end = first + steps;
  }
}

// The integrator's state between steps, as named values in the checkpoint.
template <class ExecSpace>
auto Simulation<ExecSpace>::integrator_values(const Clock& k) -> std::vector<std::pair<std::string, double>> {
  return {{"last_move_dt", k.last_move_dt},
          {"pending_close", k.pending_close ? 1.0 : 0.0},
          {"fire.dt", k.fire.dt},
          {"fire.alpha", k.fire.alpha},
          {"fire.n_pos", static_cast<double>(k.fire.n_pos)},
          {"fire.restarts", static_cast<double>(k.fire.restarts)}};
}

template <class ExecSpace>
auto Simulation<ExecSpace>::clock_from(const io::CheckpointData& c, const std::string& file) -> Clock {
  Clock k;
  k.step = c.step;
  k.stage_index = c.stage_index;
  k.stage_start = c.stage_start;
  auto value = [&](const char* name) {
    for (const auto& [n, v] : c.integrator)
      if (n == name) return v;
    throw io::CheckpointError(file,
                              std::string("lacks the integrator value '") + name + "' (written by another build?)");
  };
  k.last_move_dt = value("last_move_dt");
  k.pending_close = value("pending_close") != 0;
  k.fire.dt = value("fire.dt");
  k.fire.alpha = value("fire.alpha");
  k.fire.n_pos = static_cast<int>(value("fire.n_pos"));
  k.fire.restarts = static_cast<long>(value("fire.restarts"));
  return k;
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
  // intact (1) or broken (0): only the fracture effect breaks bonds
  if (scene_.has("fracture"))
    registry_.add("bond.intact", s_.bond_intact, {Rule::integers_in(0, 1, "1 (intact) or 0 (broken)")});
  else
    registry_.add("bond.intact", s_.bond_intact, {Rule::integers_in(1, 1, "1 (intact: no fracture effect)")});
  // the held DOFs the stage's actions set: any combination of the kDof* bits
  registry_.add("element.dof_mask", s_.dof_mask, {Rule::integers_in(0, kDofAll, "a DOF mask of kDof* bits")});
  // the step an element tripped the stability guard at: a checkpoint holds
  // only states that passed the stability check, and any trip fails it
  registry_.add("integrator.guard_tripped", guard_.tripped,
                {Rule::integers_in(
                    -1, -1, "-1 (never tripped: a checkpoint holds only states that passed the stability check)")});
  // the box's edges (they change under deform_box) and those at the stage's start
  for (int c = 0; c < 3; ++c) box_state_(c) = box_state_(3 + c) = s_.box.length[c];
  registry_.add("box.length", box_state_, {Rule::finite()});
  registry_.add("box.remap", box_remap_, {Rule::finite()});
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
auto Simulation<ExecSpace>::restore_from(const io::CheckpointData& c, typename Registry::Copy from, const Clock& k,
                                         const std::string& file) -> void {
  step_ = k.step;
  time_ = step_ * dt_;
  restoring_ = true;
  if (k.stage_index >= 0) begin_stage(scene_.stages.at(k.stage_index));
  restoring_ = false;
  protocol_.set_stage_start(k.stage_start);
  if (from == Registry::Copy::Live)
    registry_.load(c.arrays, file);
  else
    registry_.restore(from);
  last_move_dt_ = k.last_move_dt;
  velocity_verlet_.set_pending(k.pending_close);
  fire_.controller().set_state(k.fire);
  forces_step_ = -1;
  for (int c = 0; c < 3; ++c)
    if (s_.box.periodic[c]) s_.box.length[c] = box_state_(c);
  recompute_topology();  // from the restored intact flags
  for (auto& st : stages_) st->after_restore(s_);
}

template <class ExecSpace>
auto Simulation<ExecSpace>::note_stage_entry() -> void {
  if (!restoring_ && !replaying_) stage_entries_.push_back({step_, protocol_.stage_index(), forces_step_ == step_});
}

template <class ExecSpace>
auto Simulation<ExecSpace>::enter_recorded_stages(bool after_compute) -> void {
  for (const auto& e : stage_entries_)
    if (e.step == step_ && e.after_compute == after_compute && e.stage > protocol_.stage_index() && e.stage >= 0)
      begin_stage(scene_.stages[e.stage]);
}

template <class ExecSpace>
auto Simulation<ExecSpace>::after_effect(const std::string& effect) -> void {
  if (fault_.armed() && fault_.step == step_ && fault_.effect == effect) {
    const double nan = std::nan("");
    if (fault_.effect == "integration") {
      Kokkos::deep_copy(Kokkos::subview(s_.x, fault_.element, 0), nan);
      forget_motion();
    } else
      Kokkos::deep_copy(Kokkos::subview(s_.force, fault_.element, 0), nan);
  }
  if (probe_) probe_(effect);
}

}  // namespace cntdem
