#pragma once
// What an effect is, as data: its name, the scene section it reads with each
// key's type, unit, range, default and help, where it runs in a step, the
// energies it contributes, the state it carries and what it needs. The scene
// reader checks a section against it, `cntdem effects` prints it, and the
// run's thermo columns, H5MD observables and record come from it. Host-only:
// no Kokkos here, so the scene library can use it in every build.
#include <string>
#include <vector>

#include "scene/quantity.hpp"
#include "scene/scene_types.hpp"

namespace cntdem {

struct KeySchema {
  enum class Kind { Choice, Number, Quantity };
  std::string name;
  Kind kind = Kind::Number;
  std::vector<std::string> choices;         // Choice: allowed values
  Dimension dimension = Dimension::Length;  // Quantity
  std::string unit;                         // Quantity: the unit of lo, hi and the default ("A", "1/ps")
  double lo = 0, hi = 0;                    // Number, Quantity: allowed range, inclusive
  std::string default_text;                 // as documented: "incremental", "10 A", "from [model] preset"
  double default_value = 0;                 // Number, Quantity (internal units); Choice: default_text
  std::string help;

  static KeySchema choice(std::string name, std::vector<std::string> choices, std::string def, std::string help) {
    KeySchema k;
    k.name = std::move(name), k.kind = Kind::Choice, k.choices = std::move(choices);
    k.default_text = std::move(def), k.help = std::move(help);
    return k;
  }
  static KeySchema number(std::string name, double lo, double hi, std::string def, std::string help,
                          double default_value = 0) {
    KeySchema k;
    k.name = std::move(name), k.kind = Kind::Number, k.lo = lo, k.hi = hi;
    k.default_text = std::move(def), k.help = std::move(help), k.default_value = default_value;
    return k;
  }
  static KeySchema quantity(std::string name, Dimension d, std::string unit, double lo, double hi, std::string def,
                            std::string help, double default_value = 0) {
    KeySchema k;
    k.name = std::move(name), k.kind = Kind::Quantity, k.dimension = d, k.unit = std::move(unit), k.lo = lo, k.hi = hi;
    k.default_text = std::move(def), k.help = std::move(help), k.default_value = default_value;
    return k;
  }
  std::string type_text() const;  // "one of: a, b", "number in [0, 0.99]", "length in [0.1, 1000] A"
};

struct EffectSchema {
  // Where in a step the effect's kernels run (docs/extending.md, "The step"):
  // in the force evaluation, after all forces (e.g. testing bond strengths),
  // at the end of the step, fused into the integration kernels, or inside
  // another effect's law (rippling changes the bonds' bending law).
  enum class Point { Forces, AfterForces, EndOfStep, Integration, BondLaw };
  std::string name;         // as listed in [scene] effects
  std::string description;  // one line
  std::string section;  // the scene table its keys live in ("" = none); a stage may override keys in [stage.<section>]
  std::vector<KeySchema> keys;
  Point point = Point::Forces;
  int order = 0;                              // the pipeline's effects run in increasing order
  std::vector<std::string> required_effects;  // effects that must be listed with it (fracture: bonds)
  std::vector<std::string> energies;  // energy terms, by name: "bond" -> thermo "E_bond[eV]", H5MD "bond_energy"
  std::string state;                  // what it carries between steps (checkpointed)
  std::string needs;                  // e.g. "a neighbour list"
  // The scene reader fills Scene::effect_params[name] from the section by
  // these keys (defaults included). The first effects keep typed fields in
  // Scene, read by hand, and say false.
  bool read_by_schema = true;

  // Runs kernels of its own (a stage of the pipeline), rather than inside
  // the integrators or another effect's kernels.
  bool in_pipeline() const { return point != Point::Integration && point != Point::BondLaw; }

  const KeySchema* key(const std::string& name) const {
    for (const auto& k : keys)
      if (k.name == name) return &k;
    return nullptr;
  }
};

}  // namespace cntdem
