#pragma once
// The scene's choices as types. A scene file spells each choice as a word;
// the reader turns it into one of these enums once, and nothing after parsing
// compares strings. Each enum's spellings live in one table (Names<E>), which
// the reader's allowed values, the error messages and the run record use.
// Host-only: no Kokkos here.
#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dof_bits.hpp"
#include "scene/quantity.hpp"

namespace cntdem {

template <class E>
struct NamedValue {
  E value;
  const char* name;
};

// A choice's spellings, in declaration order; specialised for each enum below.
template <class E>
struct Names;

template <class E>
const char* name_of(E e) {
  for (const auto& nv : Names<E>::values)
    if (nv.value == e) return nv.name;
  return "?";
}

template <class E>
std::optional<E> value_named(std::string_view s) {
  for (const auto& nv : Names<E>::values)
    if (s == nv.name) return nv.value;
  return std::nullopt;
}

template <class E>
std::vector<std::string> names_of() {
  std::vector<std::string> out;
  for (const auto& nv : Names<E>::values) out.emplace_back(nv.name);
  return out;
}

#define CNTDEM_NAMES(E, ...)                                 \
  template <>                                                \
  struct Names<E> {                                          \
    static constexpr NamedValue<E> values[] = {__VA_ARGS__}; \
  }

// [bonds] formulation: docs/bond_formulations.md
enum class BondFormulation { Incremental, Total };
CNTDEM_NAMES(BondFormulation, {BondFormulation::Incremental, "incremental"}, {BondFormulation::Total, "total"});

// [vdw] rule, energy and cutoff: docs/vdw_pair_rules.md
enum class VdwRule { Nearest, Multi };
CNTDEM_NAMES(VdwRule, {VdwRule::Nearest, "nearest"}, {VdwRule::Multi, "multi"});
enum class VdwEnergy { Eq1, Eq2 };
CNTDEM_NAMES(VdwEnergy, {VdwEnergy::Eq1, "eq1"}, {VdwEnergy::Eq2, "eq2"});
enum class VdwCutoff { Hard, Tapered };
CNTDEM_NAMES(VdwCutoff, {VdwCutoff::Hard, "hard"}, {VdwCutoff::Tapered, "tapered"});

// [precision] forces: the scalar of the force laws (kernels/force_precision.hpp)
enum class ForcePrecision { Double, Mixed };
CNTDEM_NAMES(ForcePrecision, {ForcePrecision::Double, "double"}, {ForcePrecision::Mixed, "mixed"});

// [time] integrator
enum class Integrator { Leapfrog, VelocityVerlet };
CNTDEM_NAMES(Integrator, {Integrator::Leapfrog, "leapfrog"}, {Integrator::VelocityVerlet, "velocity_verlet"});

// [[stage]] method: damped dynamics with the scene's integrator, or FIRE minimisation
enum class StageMethod { Dynamics, Fire };
CNTDEM_NAMES(StageMethod, {StageMethod::Dynamics, "dynamics"}, {StageMethod::Fire, "fire"});

// [[stage.action]] ramp: how a load or prescribed motion grows over its stage
enum class Ramp { None, Linear, Smooth };
CNTDEM_NAMES(Ramp, {Ramp::None, "none"}, {Ramp::Linear, "linear"}, {Ramp::Smooth, "smooth"});
// How a stage's load grows over the stage: f in [0, 1] is its progress.
inline double smooth_ramp(double f) { return 0.5 * (1.0 - std::cos(M_PI * f)); }
inline double ramp_factor(Ramp ramp, double f) {
  switch (ramp) {
    case Ramp::Linear: return f;
    case Ramp::Smooth: return smooth_ramp(f);
    case Ramp::None: break;
  }
  return 1.0;
}

// [[stage.action]] dofs of a fix
enum class DofSet { All, Translation, Rotation };
CNTDEM_NAMES(DofSet, {DofSet::All, "all"}, {DofSet::Translation, "translation"}, {DofSet::Rotation, "rotation"});
constexpr int dof_mask(DofSet d) {
  return d == DofSet::All ? kDofAll : d == DofSet::Translation ? kDofTranslation : kDofRotation;
}

// [scene] analysis
enum class Analysis { None, Ring, TubePair, Beam, Vibration, Bending, Bundles };
CNTDEM_NAMES(Analysis, {Analysis::None, "none"}, {Analysis::Ring, "ring"}, {Analysis::TubePair, "tube_pair"},
             {Analysis::Beam, "beam"}, {Analysis::Vibration, "vibration"}, {Analysis::Bending, "bending"},
             {Analysis::Bundles, "bundles"});

// [generator] type
enum class GeneratorType { None, Film, Bundle, Agglomerate };
CNTDEM_NAMES(GeneratorType, {GeneratorType::Film, "film"}, {GeneratorType::Bundle, "bundle"},
             {GeneratorType::Agglomerate, "agglomerate"});

// ---- stage actions ------------------------------------------------------------
enum class ActionType { Fix, Velocity, AngularVelocity, Force, Moment, BendLoop, DeformBox };
CNTDEM_NAMES(ActionType, {ActionType::Fix, "fix"}, {ActionType::Velocity, "velocity"},
             {ActionType::AngularVelocity, "angular_velocity"}, {ActionType::Force, "force"},
             {ActionType::Moment, "moment"}, {ActionType::BendLoop, "bend_loop"},
             {ActionType::DeformBox, "deform_box"});

// deform_box: the box's axis, and whether positions follow the box (affine) or stay.
enum class Axis { X, Y, Z };
CNTDEM_NAMES(Axis, {Axis::X, "x"}, {Axis::Y, "y"}, {Axis::Z, "z"});
enum class BoxRemap { Affine, None };
CNTDEM_NAMES(BoxRemap, {BoxRemap::Affine, "x"}, {BoxRemap::None, "none"});

// What each action type is, in one place: the scene reader checks an action
// against it, the kinematic-conflict check and the protocol take its DOF mask
// from it, and the precision policy and the load checks its kind of value.
struct ActionTypeInfo {
  ActionType type;
  enum class Target { Group, Tube, Box } target;  // acts on a [[group]], a whole tube, or the box
  bool has_value;                                 // a 3-vector `value` with units
  Dimension value_dimension;                      // of `value` (when has_value)
  const char* value_unit;                         // its internal unit, as the reader reports it ("" without a value)
  bool load;                                      // adds to the forces (force, moment); else sets velocities
  int held_dofs;                                  // DOFs it sets (fix: by its dofs; 0 for loads)
  bool rampable;                                  // takes `ramp`
  bool in_fire;                                   // allowed in a FIRE stage (a minimiser has no prescribed motion)
  const char* help;
};

inline constexpr ActionTypeInfo kActionTypes[] = {
    {ActionType::Fix, ActionTypeInfo::Target::Group, false, Dimension::Length, "", false, kDofAll, false, true,
     "hold the group's DOFs (dofs = all | translation | rotation) at zero velocity"},
    {ActionType::Velocity, ActionTypeInfo::Target::Group, true, Dimension::Velocity, "A/ps", false, kDofTranslation,
     true, false, "prescribe the group's translational velocity"},
    {ActionType::AngularVelocity, ActionTypeInfo::Target::Group, true, Dimension::AngularVelocity, "rad/ps", false,
     kDofRotation, true, false, "prescribe the group's angular velocity"},
    {ActionType::Force, ActionTypeInfo::Target::Group, true, Dimension::Force, "eV/A", true, 0, true, true,
     "add a force to each element of the group"},
    {ActionType::Moment, ActionTypeInfo::Target::Group, true, Dimension::Moment, "eV", true, 0, true, true,
     "add a moment to each element of the group"},
    {ActionType::BendLoop, ActionTypeInfo::Target::Tube, false, Dimension::Length, "", false, kDofAll, false, false,
     "drive a whole tube along a smooth helix into an overlapping ring (first stage only)"},
    {ActionType::DeformBox, ActionTypeInfo::Target::Box, false, Dimension::Length, "", false, 0, false, false,
     "strain the periodic box along an axis, to a final strain over the stage or at a constant rate; remap = x "
     "moves the positions affinely with it"},
};

inline const ActionTypeInfo& action_info(ActionType t) {
  for (const auto& a : kActionTypes)
    if (a.type == t) return a;
  return kActionTypes[0];  // unreachable: every enumerator has a row (tests/test_scene_types.cpp)
}

}  // namespace cntdem
