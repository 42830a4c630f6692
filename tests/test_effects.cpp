// The effect catalog is the one description of each effect: the scene reader
// enforces exactly the ranges and choices its schemas state, `cntdem effects`
// prints every key, and the force effects run in the schemas' order.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "effects/effect_catalog.hpp"
#include "scene/scene.hpp"

using namespace cntdem;

namespace {
std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
}  // namespace

TEST(Effects, CatalogListsEachEffectOnceInPipelineOrder) {
  std::set<std::string> names;
  int last_order = -1;
  bool fused_seen = false;
  for (const auto& e : effect_catalog()) {
    EXPECT_TRUE(names.insert(e.name).second) << e.name;
    EXPECT_FALSE(e.description.empty()) << e.name;
    if (e.in_pipeline()) {
      EXPECT_FALSE(fused_seen) << "the pipeline's effects come first";
      EXPECT_GT(e.order, last_order) << e.name;
      last_order = e.order;
      // every force effect has an energy, except the bath, whose work is not a potential
      if (e.name != "thermostat") EXPECT_FALSE(e.energies.empty()) << e.name << " contributes no energy term";
    } else {
      fused_seen = true;
    }
    for (const auto& k : e.keys) {
      if (k.kind == KeySchema::Kind::Choice)
        EXPECT_FALSE(k.choices.empty()) << e.name << "." << k.name;
      else
        EXPECT_LE(k.lo, k.hi) << e.name << "." << k.name;
      EXPECT_FALSE(k.default_text.empty()) << e.name << "." << k.name;
    }
  }
  for (const char* n : {"bonds", "fracture", "rippling", "vdw", "local_damping", "viscous_damping"})
    EXPECT_TRUE(names.count(n)) << n;
  EXPECT_LT(find_effect("bonds")->order, find_effect("vdw")->order);
  EXPECT_LT(find_effect("bonds")->order, find_effect("fracture")->order);  // it reads the bond loads
  for (const auto& e : effect_catalog())
    for (const auto& r : e.required_effects) EXPECT_NE(find_effect(r), nullptr) << e.name << " requires " << r;
  EXPECT_EQ(find_effect("no_such_effect"), nullptr);
}

TEST(Effects, DescriptionNamesEveryKeyWithItsRange) {
  const std::string text = describe_effects();
  for (const auto& e : effect_catalog()) {
    EXPECT_NE(text.find("\n" + e.name + " - "), std::string::npos) << e.name;
    for (const auto& k : e.keys)
      EXPECT_NE(text.find("    " + k.name + ": " + k.type_text()), std::string::npos) << k.name;
  }
  EXPECT_NE(text.find("skin: length in [0.1, 1000] A"), std::string::npos) << text;
}

// Every numeric key of every effect section: a value past the schema's upper
// end is refused naming the key, the value at the end is accepted. So the
// reader's ranges are the schema's, not a second copy.
TEST(Effects, SceneReaderEnforcesTheSchemaRanges) {
  const std::string tube = "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 10\n[[stage]]\nsteps = 1\n";
  for (const auto& e : effect_catalog()) {
    for (const auto& k : e.keys) {
      if (k.kind == KeySchema::Kind::Choice) continue;
      auto scene = [&](double v) {
        std::string extra = e.name == "vdw" && k.name == "taper_width" ? "cutoff = \"tapered\"\n" : "";
        const std::string value = k.kind == KeySchema::Kind::Quantity ? "\"" + fmt(v) + " " + k.unit + "\"" : fmt(v);
        return "[scene]\nname = \"s\"\neffects = [\"bonds\", \"" + e.name + "\"]\n[model]\npreset = \"paper\"\n" +
               tube + "[" + e.section + "]\n" + extra + k.name + " = " + value + "\n";
      };
      const std::string where = e.section + "." + k.name;
      try {
        parse_scene(scene(k.hi * 10 + 1), "range.toml");
        ADD_FAILURE() << where << " accepted a value past " << k.hi;
      } catch (const SceneError& err) {
        EXPECT_NE(std::string(err.what()).find("'" + where + "'"), std::string::npos) << err.what();
      }
      if (k.name == "taper_width" || k.name == "skin") continue;  // the upper ends are refused later, against the tube
      EXPECT_NO_THROW(parse_scene(scene(k.hi), "range.toml")) << where;
    }
  }
}

TEST(Effects, UnknownEffectsAndSectionsOfUnlistedEffectsAreRefused) {
  const std::string rest = "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 10\n[[stage]]\nsteps = 1\n";
  try {
    parse_scene("[scene]\nname = \"s\"\neffects = [\"bonds\", \"gravity\"]\n" + rest, "u.toml");
    ADD_FAILURE();
  } catch (const SceneError& err) {
    EXPECT_NE(std::string(err.what()).find("unknown effect \"gravity\" (known: " + effect_names()), std::string::npos)
        << err.what();
  }
  try {
    parse_scene("[scene]\nname = \"s\"\neffects = [\"bonds\"]\n" + rest + "[vdw]\nskin = \"5 A\"\n", "u.toml");
    ADD_FAILURE();
  } catch (const SceneError& err) {
    EXPECT_NE(std::string(err.what()).find("section given but effect \"vdw\" is not in scene.effects"),
              std::string::npos)
        << err.what();
  }
  try {  // a shared section: the key's own effect must be listed
    parse_scene("[scene]\nname = \"s\"\neffects = [\"bonds\", \"local_damping\"]\n" + rest +
                    "[damping]\nviscous_rate = \"1 1/ps\"\n",
                "u.toml");
    ADD_FAILURE();
  } catch (const SceneError& err) {
    EXPECT_NE(std::string(err.what()).find("'damping.viscous_rate': given but effect \"viscous_damping\""),
              std::string::npos)
        << err.what();
  }
}

// ---- the scene's choices as types (scene/scene_types.hpp) --------------------

template <class E>
void expect_names_round_trip(std::size_t count) {
  const auto names = names_of<E>();
  EXPECT_EQ(names.size(), count);
  std::set<std::string> seen;
  for (const auto& n : names) {
    EXPECT_TRUE(seen.insert(n).second) << n << " spelled twice";
    const auto v = value_named<E>(n);
    ASSERT_TRUE(v.has_value()) << n;
    EXPECT_EQ(name_of(*v), n);
  }
  EXPECT_FALSE(value_named<E>("no such choice").has_value());
}

TEST(SceneTypes, EveryChoiceHasOneSpellingThatReadsBack) {
  expect_names_round_trip<BondFormulation>(2);
  expect_names_round_trip<VdwRule>(2);
  expect_names_round_trip<VdwEnergy>(2);
  expect_names_round_trip<VdwCutoff>(2);
  expect_names_round_trip<ForcePrecision>(2);
  expect_names_round_trip<Integrator>(2);
  expect_names_round_trip<StageMethod>(2);
  expect_names_round_trip<Ramp>(3);
  expect_names_round_trip<DofSet>(3);
  expect_names_round_trip<Analysis>(7);
  expect_names_round_trip<GeneratorType>(3);  // None is "no [generator]", not a spelling
  expect_names_round_trip<ActionType>(7);
  expect_names_round_trip<Axis>(3);
  expect_names_round_trip<BoxRemap>(2);
}

// The schemas' allowed values are the enums' spellings, so `cntdem effects`
// and the reader cannot drift apart.
TEST(SceneTypes, SchemaChoicesAreTheEnumSpellings) {
  EXPECT_EQ(find_effect("bonds")->key("formulation")->choices, names_of<BondFormulation>());
  EXPECT_EQ(find_effect("vdw")->key("rule")->choices, names_of<VdwRule>());
  EXPECT_EQ(find_effect("vdw")->key("energy")->choices, names_of<VdwEnergy>());
  EXPECT_EQ(find_effect("vdw")->key("cutoff")->choices, names_of<VdwCutoff>());
}

// One row per action type, and each row says what the reader, the conflict
// check and the protocol rely on.
TEST(SceneTypes, ActionTableHasOneConsistentRowPerType) {
  std::set<int> rows;
  for (const auto& a : kActionTypes) {
    EXPECT_TRUE(rows.insert(static_cast<int>(a.type)).second) << name_of(a.type);
    EXPECT_EQ(action_info(a.type).type, a.type);
    if (a.target == ActionTypeInfo::Target::Box) {  // acts on the box: no load, no element DOF
      EXPECT_FALSE(a.load);
      EXPECT_EQ(a.held_dofs, 0);
    } else {
      EXPECT_EQ(a.load, a.held_dofs == 0) << name_of(a.type) << ": a load holds no DOF, a constraint some";
    }
    EXPECT_EQ(a.held_dofs & ~kDofAll, 0) << name_of(a.type);
    if (a.load) EXPECT_TRUE(a.has_value) << name_of(a.type);
  }
  EXPECT_EQ(rows.size(), names_of<ActionType>().size());
  ActionSpec fix;
  fix.type = ActionType::Fix;
  fix.dofs = DofSet::Rotation;
  EXPECT_EQ(held_dofs(fix), kDofRx | kDofRy | kDofRz);
  fix.dofs = DofSet::Translation;
  EXPECT_EQ(held_dofs(fix), kDofX | kDofY | kDofZ);
  ActionSpec v;
  v.type = ActionType::Velocity;
  EXPECT_EQ(held_dofs(v), kDofX | kDofY | kDofZ);
  v.type = ActionType::AngularVelocity;
  EXPECT_EQ(held_dofs(v), kDofRx | kDofRy | kDofRz);
  v.type = ActionType::BendLoop;
  EXPECT_EQ(held_dofs(v), kDofAll);
}

// The table decides what the reader accepts: a fire stage takes exactly the
// rows marked in_fire, and the message lists them.
TEST(SceneTypes, FireStageAcceptsExactlyTheTablesFireActions) {
  const std::string head =
      "[scene]\nname = \"f\"\neffects = [\"bonds\"]\n[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 5\n"
      "[[group]]\nname = \"g\"\ntube = \"t\"\nelements = [0, 0]\n[[stage]]\nsteps = 10\nmethod = \"fire\"\n";
  for (const auto& a : kActionTypes) {
    if (a.type == ActionType::BendLoop) continue;
    const bool box = a.target == ActionTypeInfo::Target::Box;
    std::string act = "[[stage.action]]\ntype = \"" + std::string(name_of(a.type)) + "\"\n" +
                      (box ? "axis = \"x\"\nstrain = 0.1\n" : "group = \"g\"\n");
    const std::string zero = "\"0 " + std::string(a.value_unit) + "\"";
    if (a.has_value) act += "value = [" + zero + ", " + zero + ", " + zero + "]\n";
    try {
      parse_scene(head + act, "f.toml");
      EXPECT_TRUE(a.in_fire) << name_of(a.type) << " was accepted in a fire stage";
    } catch (const SceneError& e) {
      EXPECT_FALSE(a.in_fire) << name_of(a.type) << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find("allows only fix, force, moment actions"), std::string::npos) << e.what();
    }
  }
}
