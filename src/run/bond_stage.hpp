#pragma once
// The bonds effect with the incremental (PFC3D) formulation: the bond
// memory is integrated from the relative motion over each step's increment.
#include "bond_forces.hpp"
#include "bond_virial.hpp"
#include "run/force_stage.hpp"

namespace cntdem {

template <class ExecSpace>
class BondStage final : public ForceStage<ExecSpace> {
 public:
  // mixed: the spring law in float ([precision] forces = "mixed")
  // bending: the bending law (linear, or rippling when that effect is listed)
  BondStage(const SystemState<ExecSpace>& s, bool mixed, const BendingLaw& bending = BendingLaw{})
      : bonds_(s, mixed, bending) {}
  std::string label() const override { return "bonds"; }
  // the incremental law integrates the relative motion over the increment
  void compute(const SystemState<ExecSpace>& s, const StepContext& step, KernelTimers& timers) override {
    timers.time("bonds::parallel_bond", [&] { bonds_.compute(s, step.increment, step.remap); });
    timers.time("bonds::gather", [&] { bonds_.gather(s, first_write_); });
  }
  // The gather writes every element: as the pipeline's first stage it replaces the force clear.
  bool take_first_write() override { return first_write_ = true; }
  std::vector<std::pair<std::string, double>> energies() const override { return {{"bond", bonds_.energy()}}; }
  bool virial(const SystemState<ExecSpace>& s, Tensor3& w) const override {
    w += bond_virial(s, bonds_.force_on_j());
    return true;
  }
  std::optional<BondLoads<ExecSpace>> bond_loads() const override {
    return BondLoads<ExecSpace>{bonds_.force_on_j(), bonds_.moment_on_j(), {}};
  }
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
  bool first_write_ = false;
  BondForces<ExecSpace> bonds_;
};

}  // namespace cntdem
