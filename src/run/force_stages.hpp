#pragma once
// The force effects a scene can ask for, as pipeline stages: each owns its
// kernels and state, has a label, and is built only when the scene lists it.
#include <memory>
#include <nlohmann/json.hpp>
#include <utility>
#include <stdexcept>
#include <string>
#include <vector>

#include "bond_forces.hpp"
#include "neighbor_list.hpp"
#include "run/kernel_timers.hpp"
#include "run/state_registry.hpp"
#include "run/vdw_stage.hpp"

namespace cntdem {

// Where a force evaluation stands in the run.
struct StepContext {
  long step = 0;
  double time = 0;       // ps, at the start of the step
  double dt = 0;         // ps, the run's time step
  double increment = 0;  // ps, the time over which the current velocities moved the system (0 at first)
};

// One force effect of the pipeline (its schema: src/effects/<name>_effect.cpp;
// built by make_force_stage, run/force_stage_factory.hpp).
template <class ExecSpace>
class ForceStage {
 public:
  virtual ~ForceStage() = default;
  virtual std::string label() const = 0;  // the effect's name
  virtual void compute(const SystemState<ExecSpace>& s, const StepContext& step, KernelTimers& timers) = 0;
  // The energy terms of the last compute, by the schema's names ("bond" -> E_bond).
  virtual std::vector<std::pair<std::string, double>> energies() const = 0;
  // A run-time check after a checked step (throws with the reason), and what
  // the effect adds to the run record (e.g. neighbour-list statistics).
  virtual void check() const {}
  virtual void record(nlohmann::json&) const {}
  // State the stage carries from step to step, for checkpoints (names are
  // prefixed by the stage); and what to redo once it has been restored.
  virtual void checkpoint_views(StateRegistry<ExecSpace>&) const {}
  virtual void after_restore(const SystemState<ExecSpace>&) {}
};

template <class ExecSpace>
class BondStage final : public ForceStage<ExecSpace> {
 public:
  // mixed: the spring law in float ([precision] forces = "mixed")
  BondStage(const SystemState<ExecSpace>& s, bool mixed) : bonds_(s, mixed) {}
  std::string label() const override { return "bonds"; }
  // the incremental law integrates the relative motion over the increment
  void compute(const SystemState<ExecSpace>& s, const StepContext& step, KernelTimers& timers) override {
    timers.time("bonds::parallel_bond", [&] { bonds_.compute(s, step.increment); });
    timers.time("bonds::gather", [&] { bonds_.gather(s); });
  }
  std::vector<std::pair<std::string, double>> energies() const override { return {{"bond", bonds_.energy()}}; }
  // The bond memory Views: forces().for_each_state_view(visit).
  const BondForces<ExecSpace>& forces() const { return bonds_; }
  void checkpoint_views(StateRegistry<ExecSpace>& r) const override {
    bonds_.for_each_state_view([&](const char* name, const auto& view) {
      r.add(std::string("bond.incremental.") + name, view, {memory_rule(name)});
    });
  }
  // The normal is the unit bond direction; the rest is force and moment memory.
  static ValueRule memory_rule(const std::string& name) {
    if (name == "normal") return ValueRule::unit_rows("a unit vector");
    if (name == "normal_force" || name == "shear_force" || name == "twist_moment" || name == "bend_moment")
      return ValueRule::finite();
    throw std::logic_error("BondStage: no checkpoint value rule for the bond memory '" + name + "'");
  }

 private:
  BondForces<ExecSpace> bonds_;
};

template <class ExecSpace>
class VdwStage final : public ForceStage<ExecSpace> {
 public:
  // The pair rule and contact law come from the scene's [vdw] table (see run/vdw_stage.hpp);
  // the rule may widen the neighbour list's reach before the list is made.
  VdwStage(const SystemState<ExecSpace>& s, const Scene& sc, const TubeParams& p, NeighborParams np)
      : pairs_(make_vdw_pairs(s, sc, p, np)), nlist_(s, np) {}
  std::string label() const override { return "vdw"; }
  void compute(const SystemState<ExecSpace>& s, const StepContext&, KernelTimers& timers) override {
    bool rebuild = false;
    timers.time("vdw::displacement_check", [&] { rebuild = nlist_.needs_rebuild(s); });
    if (rebuild) {
      timers.time("vdw::neighbor_build", [&] { nlist_.build(s); });
      build_count_(0) = nlist_.builds();
    }
    pairs_->compute(s, nlist_, timers);
  }
  std::vector<std::pair<std::string, double>> energies() const override { return {{"vdw", pairs_->energy()}}; }
  void check() const override { pairs_->check(); }
  void record(nlohmann::json& rec) const override {
    rec["neighbor_list"] = {{"builds", nlist_.builds()}, {"pairs", nlist_.pairs()}, {"memory_bytes", nlist_.memory_bytes()}};
  }
  // The candidate set and the rebuild schedule depend on where the list was
  // last built, so a restart rebuilds it at those positions (then puts the
  // current ones back): the continuation sees exactly the same list.
  void checkpoint_views(StateRegistry<ExecSpace>& r) const override {
    r.add("vdw.neighbor_list.build_positions", nlist_.build_positions(), {ValueRule::finite()});
    r.add("vdw.neighbor_list.builds", build_count_,
          {ValueRule::integers_from(0, "a build count")});
  }
  void after_restore(const SystemState<ExecSpace>& s) override {
    nlist_.set_build_count(0);  // never built yet: the next step builds it
    if (build_count_(0) == 0) return;
    typename SystemState<ExecSpace>::Vec now("cntdem::vdw::restore_positions", s.n);
    Kokkos::deep_copy(now, s.x);
    Kokkos::deep_copy(s.x, nlist_.build_positions());
    nlist_.build(s);
    Kokkos::deep_copy(s.x, now);
    nlist_.set_build_count(build_count_(0));
  }
  const NeighborList<ExecSpace>& neighbors() const { return nlist_; }
  Kokkos::View<int*, DeviceOf<ExecSpace>> contact_count() const { return pairs_->contact_count(); }

 private:
  std::unique_ptr<VdwPairs<ExecSpace>> pairs_;  // built first: it sets the list's reach
  NeighborList<ExecSpace> nlist_;
  Kokkos::View<long*, Kokkos::HostSpace> build_count_{"cntdem::vdw::build_count", 1};  // mirrors nlist_.builds(), for checkpoints
};

}  // namespace cntdem
