#pragma once
// The bonds effect with the total (objective) formulation: forces from the
// current state against the reference formed when the stage is built.
#include <stdexcept>
#include <string>

#include "bond_forces_total.hpp"
#include "bond_virial.hpp"
#include "run/force_stage.hpp"

namespace cntdem {

template <class ExecSpace>
class TotalBondStage final : public ForceStage<ExecSpace> {
 public:
  // mixed: the bond law in float ([precision] forces = "mixed")
  // bending: the bending law (linear, or rippling when that effect is listed)
  TotalBondStage(const SystemState<ExecSpace>& s, bool mixed, const BendingLaw& bending = BendingLaw{})
      : bonds_(s, mixed, bending) {}
  std::string label() const override { return "bonds"; }
  // Nothing is integrated: the increment time is not needed.
  void compute(const SystemState<ExecSpace>& s, const StepContext&, KernelTimers& timers) override {
    timers.time("bonds::parallel_bond_total", [&] { bonds_.compute(s); });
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
    return BondLoads<ExecSpace>{bonds_.force_on_j(), bonds_.moment_on_j(), bonds_.energy_of_bond()};
  }
  // The reference-state Views: forces().for_each_state_view(visit).
  const BondForcesTotal<ExecSpace>& forces() const { return bonds_; }
  void checkpoint_views(StateRegistry<ExecSpace>& r) const override {
    bonds_.for_each_state_view([&](const char* name, const auto& view) {
      r.add(std::string("bond.total.") + name, view, {reference_rule(name)});
    });
  }
  // A rest length, and each end's bond frame as a (normalised) quaternion.
  static ValueRule reference_rule(const std::string& name) {
    if (name == "reference_length") return ValueRule::positive();
    if (name == "reference_frame_i" || name == "reference_frame_j") return ValueRule::unit_rows("a unit quaternion");
    throw std::logic_error("TotalBondStage: no checkpoint value rule for the bond reference '" + name + "'");
  }

 private:
  bool first_write_ = false;
  BondForcesTotal<ExecSpace> bonds_;
};

}  // namespace cntdem
