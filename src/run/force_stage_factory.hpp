#pragma once
// The force stage of an effect: one line per force effect of the catalog
// (src/effects/effect_catalog.cpp). The stage order is the catalog's.
#include <memory>
#include <stdexcept>
#include <vector>

#include "system/host_system.hpp"
#include "effects/effect_schema.hpp"
#include "effects/rippling.hpp"
#include "run/bond_stage.hpp"
#include "run/force_stage.hpp"
#include "run/fracture_stage.hpp"
#include "run/substrate_stage.hpp"
#include "run/thermostat_stage.hpp"
#include "run/total_bond_stage.hpp"
#include "run/vdw_stage.hpp"
#include "scene/scene.hpp"

namespace cntdem {

// Null when the effect has nothing to act on (bonds in a system of single
// elements). `built`: the stages made so far, in the pipeline's order, for an
// effect that reads another's results (fracture reads the bond loads).
template <class ExecSpace>
std::unique_ptr<ForceStage<ExecSpace>> make_force_stage(
    const EffectSchema& effect, const SystemState<ExecSpace>& s, const Scene& scene, const HostSystem& host,
    const std::vector<std::unique_ptr<ForceStage<ExecSpace>>>& built) {
  const bool mixed = scene.precision.forces == ForcePrecision::Mixed;  // the laws in float
  if (effect.name == "bonds") {
    if (s.n_bonds == 0) return nullptr;
    const BendingLaw bending = bending_law(scene);
    if (scene.bonds.formulation == BondFormulation::Total)
      return std::make_unique<TotalBondStage<ExecSpace>>(s, mixed, bending);
    return std::make_unique<BondStage<ExecSpace>>(s, mixed, bending);
  }
  if (effect.name == "fracture") {
    for (const auto& st : built)
      if (auto loads = st->bond_loads()) return std::make_unique<FractureStage<ExecSpace>>(s, scene, host, *loads);
    return nullptr;  // no bonds to break
  }
  if (effect.name == "vdw") {
    const TubeParams& p = host.types.at(0);
    return std::make_unique<VdwStage<ExecSpace>>(s, scene, p, vdw_neighbor_params(scene, p));
  }
  if (effect.name == "substrate") return std::make_unique<SubstrateStage<ExecSpace>>(s, scene, host);
  if (effect.name == "thermostat") return std::make_unique<ThermostatStage<ExecSpace>>(scene);
  throw std::logic_error("effect '" + effect.name + "' runs in the force evaluation but has no force stage");
}

}  // namespace cntdem
