#include "effects/effect_catalog.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace cntdem {
namespace {

// The registry: one line per effect, whose src/effects/<name>_effect.cpp
// defines <name>_effect_schema().
#define CNTDEM_EFFECTS(X) \
  X(bonds) X(fracture) X(rippling) X(vdw) X(substrate) X(local_damping) X(viscous_damping) X(thermostat)

#define CNTDEM_DECLARE_EFFECT(name) EffectSchema name##_effect_schema();
}  // namespace
CNTDEM_EFFECTS(CNTDEM_DECLARE_EFFECT)
namespace {

std::vector<EffectSchema> build_catalog() {
#define CNTDEM_LIST_EFFECT(name) name##_effect_schema(),
  std::vector<EffectSchema> all{CNTDEM_EFFECTS(CNTDEM_LIST_EFFECT)};
  for (std::size_t i = 0; i < all.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (all[i].name == all[j].name) throw std::logic_error("effect '" + all[i].name + "' registered twice");
  // the pipeline's effects in their order, then the fused ones by name
  std::stable_sort(all.begin(), all.end(), [](const EffectSchema& a, const EffectSchema& b) {
    const bool fa = !a.in_pipeline(), fb = !b.in_pipeline();
    if (fa != fb) return fb;
    return fa ? a.name < b.name : a.order < b.order;
  });
  return all;
}

const std::vector<EffectSchema>& catalog() {
  static const std::vector<EffectSchema> all = build_catalog();
  return all;
}

const char* point_text(EffectSchema::Point p) {
  switch (p) {
    case EffectSchema::Point::Forces: return "in the force evaluation of each step";
    case EffectSchema::Point::AfterForces: return "after the forces of each step (all loads known), before the move";
    case EffectSchema::Point::EndOfStep: return "at the end of each step, after the move";
    case EffectSchema::Point::Integration: return "inside the integration kernels (fused with the position update)";
    case EffectSchema::Point::BondLaw: return "inside the bonds' kernels (a change to their law)";
  }
  return "";
}

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::string KeySchema::type_text() const {
  switch (kind) {
    case Kind::Choice: {
      std::string s = "one of: ";
      for (std::size_t i = 0; i < choices.size(); ++i) s += (i ? ", " : "") + choices[i];
      return s;
    }
    case Kind::Number: return "number in [" + number_text(lo) + ", " + number_text(hi) + "]";
    case Kind::Quantity:
      return std::string(dimension_name(dimension)) + " in [" + number_text(lo) + ", " + number_text(hi) + "] " + unit +
             " (units: " + allowed_units(dimension) + ")";
  }
  return "";
}

const std::vector<EffectSchema>& effect_catalog() { return catalog(); }

const EffectSchema* find_effect(const std::string& name) {
  for (const auto& e : catalog())
    if (e.name == name) return &e;
  return nullptr;
}

std::string effect_names() {
  std::string s;
  for (const auto& e : catalog()) s += (s.empty() ? "" : ", ") + e.name;
  return s;
}

std::string describe_effects() {
  std::ostringstream o;
  o << "Effects a scene can list in [scene] effects; only the listed ones run.\n";
  for (const auto& e : catalog()) {
    o << "\n" << e.name << " - " << e.description << "\n";
    o << "  runs:     " << point_text(e.point) << "\n";
    if (!e.required_effects.empty()) {
      o << "  requires:";
      for (const auto& r : e.required_effects) o << " " << r;
      o << " (listed in [scene] effects too)\n";
    }
    if (!e.energies.empty()) {
      o << "  energies:";
      for (const auto& en : e.energies) o << " E_" << en << " [eV] (thermo.log; H5MD observables/" << en << "_energy)";
      o << "\n";
    }
    if (!e.state.empty()) o << "  state:    " << e.state << " (checkpointed)\n";
    if (!e.needs.empty()) o << "  needs:    " << e.needs << "\n";
    if (e.section.empty() || e.keys.empty()) {
      o << "  keys:     none\n";
      continue;
    }
    o << "  section:  [" << e.section << "]\n";
    for (const auto& k : e.keys) {
      o << "    " << k.name << ": " << k.type_text() << "; default " << k.default_text << "\n";
      if (!k.help.empty()) o << "      " << k.help << "\n";
    }
  }
  return o.str();
}

}  // namespace cntdem
