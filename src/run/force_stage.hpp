#pragma once
// The interface of an effect in the pipeline: each stage owns its kernels and
// state, has a label, and is built only when the scene lists it. Its forces
// are its main work; it may also act at the step's other points.
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <utility>
#include <stdexcept>
#include <string>
#include <vector>

#include "motion_watch.hpp"
#include "system_state.hpp"
#include "virial.hpp"
#include "run/kernel_timers.hpp"
#include "run/state_registry.hpp"

namespace cntdem {

// Where a force evaluation stands in the run.
struct StepContext {
  long step = 0;
  double time = 0;       // ps, at the start of the step
  double dt = 0;         // ps, the run's time step
  double increment = 0;  // ps, the time over which the current velocities moved the system (0 at first)
  // The last move's affine box remap (deform_box, remap = x), per axis: the extra relative
  // displacement it gave every pair, as a fraction of their separation now (1 - L_old/L_new).
  // Laws that integrate relative motion (incremental bonds) add it; velocities do not carry it.
  double remap[3] = {0, 0, 0};
  int stage = -1;       // index of the protocol stage being run (-1 before the first)
  double progress = 0;  // of that stage at this step, in [0, 1]
};

// A thermo quantity besides the energies (the stress components, the thermostat's temperatures):
// thermo.log column "<name>[<unit>]", H5MD observable <name>, run.json "<name>_<unit>".
struct ThermoExtra {
  std::string name, unit;
  double value = 0;
};

// The per-bond loads of the last force evaluation, for effects that read them
// (fracture): force and moment on end j at the contact; the bond's elastic
// energy where the formulation keeps it per bond (else empty: from the loads).
template <class ExecSpace>
struct BondLoads {
  typename SystemState<ExecSpace>::Vec force_j, moment_j;
  typename SystemState<ExecSpace>::Scalar energy;
};

// One force effect of the pipeline (its schema: src/effects/<name>_effect.cpp;
// built by make_force_stage, run/force_stage_factory.hpp).
template <class ExecSpace>
class ForceStage {
 public:
  virtual ~ForceStage() = default;
  virtual std::string label() const = 0;  // the effect's name
  virtual void compute(const SystemState<ExecSpace>& s, const StepContext& step, KernelTimers& timers) = 0;
  // Asked once, of the pipeline's first stage: may its compute() write (not add) every element's
  // force and torque, so that the step needs no clearing kernel? true = it will from now on.
  virtual bool take_first_write() { return false; }
  // Work at the other points of a step, for effects that need it (each
  // returns whether it ran): before the forces are cleared, after the forces
  // and the stage's loads (before velocity Verlet closes the step), and at
  // the end of the step, after the move.
  virtual bool before_forces(const SystemState<ExecSpace>&, const StepContext&, KernelTimers&) { return false; }
  virtual bool after_forces(const SystemState<ExecSpace>&, const StepContext&, KernelTimers&) { return false; }
  virtual bool end_of_step(const SystemState<ExecSpace>&, const StepContext&, KernelTimers&) { return false; }
  // The stress: enable_virial() before the run asks the stage to keep what
  // its virial needs; virial() adds -dE/d(eps) of the last compute (at its
  // positions) to w (kernels/virial.hpp) and says whether it has one.
  virtual void enable_virial() {}
  virtual bool virial(const SystemState<ExecSpace>&, Tensor3&) const { return false; }
  // The energy terms of the last compute, by the schema's names ("bond" -> E_bond).
  virtual std::vector<std::pair<std::string, double>> energies() const = 0;
  // Thermo quantities of the stage besides energies, now (the same names every call; with
  // measure = false only the names, for the column headers).
  virtual std::vector<ThermoExtra> thermo_extras(const SystemState<ExecSpace>&, bool /*measure*/) { return {}; }
  // A run-time check after a checked step (throws with the reason), and what
  // the effect adds to the run record (e.g. neighbour-list statistics).
  virtual void check() const {}
  virtual void record(nlohmann::json&) const {}
  // State the stage carries from step to step, for checkpoints (names are
  // prefixed by the stage); and what to redo once it has been restored.
  virtual void checkpoint_views(StateRegistry<ExecSpace>&) const {}
  virtual void after_restore(const SystemState<ExecSpace>&) {}
  // The bond stages' loads (nullopt for every other stage).
  virtual std::optional<BondLoads<ExecSpace>> bond_loads() const { return std::nullopt; }
  // Bonds broke in this stage since the last call (it cleared their
  // s.bond_intact flags): the chain topology is then recomputed and every
  // stage told, e.g. the vdW list is rebuilt with the new exclusions.
  virtual bool take_topology_change() { return false; }
  virtual void after_topology_change(const SystemState<ExecSpace>&) {}
  // Events since the last call, one line each, for the thermo log and the
  // progress output (a bond that broke: step, bond, mode, stresses).
  virtual std::vector<std::string> take_notes() { return {}; }
  // The stage's watch on the motion (kernels/motion_watch.hpp), for the integrator to measure
  // as it moves; null for stages that do not track motion (all but the vdW list's).
  virtual MotionWatch<ExecSpace>* motion_watch() { return nullptr; }
};

}  // namespace cntdem
