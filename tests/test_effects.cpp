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
    if (e.point == EffectSchema::Point::Forces) {
      EXPECT_FALSE(fused_seen) << "force effects come first";
      EXPECT_GT(e.order, last_order) << e.name;
      last_order = e.order;
      EXPECT_FALSE(e.energies.empty()) << e.name << " contributes no energy term";
    } else {
      fused_seen = true;
    }
    for (const auto& k : e.keys) {
      if (k.kind == KeySchema::Kind::Choice) EXPECT_FALSE(k.choices.empty()) << e.name << "." << k.name;
      else EXPECT_LE(k.lo, k.hi) << e.name << "." << k.name;
      EXPECT_FALSE(k.default_text.empty()) << e.name << "." << k.name;
    }
  }
  for (const char* n : {"bonds", "vdw", "local_damping", "viscous_damping"}) EXPECT_TRUE(names.count(n)) << n;
  EXPECT_LT(find_effect("bonds")->order, find_effect("vdw")->order);
  EXPECT_EQ(find_effect("no_such_effect"), nullptr);
}

TEST(Effects, DescriptionNamesEveryKeyWithItsRange) {
  const std::string text = describe_effects();
  for (const auto& e : effect_catalog()) {
    EXPECT_NE(text.find("\n" + e.name + " - "), std::string::npos) << e.name;
    for (const auto& k : e.keys) EXPECT_NE(text.find("    " + k.name + ": " + k.type_text()), std::string::npos) << k.name;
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
        return "[scene]\nname = \"s\"\neffects = [\"bonds\", \"" + e.name + "\"]\n[model]\npreset = \"paper\"\n" + tube +
               "[" + e.section + "]\n" + extra + k.name + " = " + value + "\n";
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
    EXPECT_NE(std::string(err.what()).find("section given but effect \"vdw\" is not in scene.effects"), std::string::npos)
        << err.what();
  }
  try {  // a shared section: the key's own effect must be listed
    parse_scene("[scene]\nname = \"s\"\neffects = [\"bonds\", \"local_damping\"]\n" + rest +
                    "[damping]\nviscous_rate = \"1 1/ps\"\n",
                "u.toml");
    ADD_FAILURE();
  } catch (const SceneError& err) {
    EXPECT_NE(std::string(err.what()).find("'damping.viscous_rate': given but effect \"viscous_damping\""), std::string::npos)
        << err.what();
  }
}
