#pragma once
// The force effects a scene can ask for, as pipeline stages: each owns its
// kernels and state, has a label, and is built only when the scene lists it.
#include <memory>
#include <string>
#include <vector>

#include "bond_forces.hpp"
#include "neighbor_list.hpp"
#include "run/kernel_timers.hpp"
#include "run/vdw_stage.hpp"

namespace cntdem {

template <class ExecSpace>
class ForceStage {
 public:
  virtual ~ForceStage() = default;
  virtual std::string label() const = 0;
  // dt_increment: the time over which the current velocities moved the system
  // (0 on the first evaluation).
  virtual void compute(const SystemState<ExecSpace>& s, double dt_increment, KernelTimers& timers) = 0;
  virtual double energy() const = 0;
};

template <class ExecSpace>
class BondStage final : public ForceStage<ExecSpace> {
 public:
  // mixed: the spring law in float ([precision] forces = "mixed")
  BondStage(const SystemState<ExecSpace>& s, bool mixed) : bonds_(s, mixed) {}
  std::string label() const override { return "bonds"; }
  void compute(const SystemState<ExecSpace>& s, double dt, KernelTimers& timers) override {
    timers.time("bonds::parallel_bond", [&] { bonds_.compute(s, dt); });
    timers.time("bonds::gather", [&] { bonds_.gather(s); });
  }
  double energy() const override { return bonds_.energy(); }
  // The bond memory Views: forces().for_each_state_view(visit).
  const BondForces<ExecSpace>& forces() const { return bonds_; }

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
  void compute(const SystemState<ExecSpace>& s, double, KernelTimers& timers) override {
    bool rebuild = false;
    timers.time("vdw::displacement_check", [&] { rebuild = nlist_.needs_rebuild(s); });
    if (rebuild) timers.time("vdw::neighbor_build", [&] { nlist_.build(s); });
    pairs_->compute(s, nlist_, timers);
  }
  double energy() const override { return pairs_->energy(); }
  void check() const { pairs_->check(); }
  const NeighborList<ExecSpace>& neighbors() const { return nlist_; }
  Kokkos::View<int*, typename ExecSpace::memory_space> contact_count() const { return pairs_->contact_count(); }

 private:
  std::unique_ptr<VdwPairs<ExecSpace>> pairs_;  // built first: it sets the list's reach
  NeighborList<ExecSpace> nlist_;
};

}  // namespace cntdem
