#pragma once
// The effects a scene can ask for: each one's schema comes from its file
// src/effects/<name>_effect.cpp, listed once in effect_catalog.cpp.
#include <string>
#include <vector>

#include "effects/effect_schema.hpp"

namespace cntdem {

// Every registered effect, force effects by their order, then the rest by name.
const std::vector<EffectSchema>& effect_catalog();
// The effect of that name, or null.
const EffectSchema* find_effect(const std::string& name);
// "bonds, vdw, ..." for messages.
std::string effect_names();

// The text `cntdem effects` prints: each effect, its section and keys with
// units, ranges and defaults, where it runs, its energies and state.
std::string describe_effects();

}  // namespace cntdem
