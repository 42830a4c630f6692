#pragma once
// The bonds effect with the total (objective) formulation: forces from the
// current state against the reference formed when the stage is built.
#include "bond_forces_total.hpp"
#include "run/force_stages.hpp"

namespace cntdem {

template <class ExecSpace>
class TotalBondStage final : public ForceStage<ExecSpace> {
 public:
  // mixed: the bond law in float ([precision] forces = "mixed")
  TotalBondStage(const SystemState<ExecSpace>& s, bool mixed) : bonds_(s, mixed) {}
  std::string label() const override { return "bonds"; }
  // Nothing is integrated: the increment time is not needed.
  void compute(const SystemState<ExecSpace>& s, double, KernelTimers& timers) override {
    timers.time("bonds::parallel_bond_total", [&] { bonds_.compute(s); });
    timers.time("bonds::gather", [&] { bonds_.gather(s); });
  }
  double energy() const override { return bonds_.energy(); }
  // The reference-state Views: forces().for_each_state_view(visit).
  const BondForcesTotal<ExecSpace>& forces() const { return bonds_; }
  void checkpoint_views(StateRegistry<ExecSpace>& r) const override {
    bonds_.for_each_state_view([&](const char* name, const auto& view) { r.add(std::string("bond.total.") + name, view); });
  }

 private:
  BondForcesTotal<ExecSpace> bonds_;
};

}  // namespace cntdem
