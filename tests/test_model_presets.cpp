// [model] preset: a scene file without it gets the accuracy study's
// recommended model, "paper" gives the paper's, and every knob's own key
// still overrides the preset. The shipped reproduction scenes state "paper".
#include <gtest/gtest.h>

#include <string>

#include "scene/model_presets.hpp"
#include "scene/scene.hpp"

using namespace cntdem;

namespace {
const std::string kTwoTubes =
    "[scene]\nname = \"m\"\neffects = [\"bonds\", \"vdw\"]\n"
    "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 10\n"
    "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 10\ncenter = [\"0 A\", \"40 A\", \"0 A\"]\n"
    "[[stage]]\nsteps = 10\n";

void expect_model(const Scene& s, const std::string& preset, const std::string& rule, const std::string& energy,
                  const std::string& cutoff, double safety) {
  EXPECT_EQ(s.model, preset);
  EXPECT_STREQ(name_of(s.vdw.rule), rule.c_str());
  EXPECT_STREQ(name_of(s.vdw.energy), energy.c_str());
  EXPECT_STREQ(name_of(s.vdw.cutoff), cutoff.c_str());
  EXPECT_DOUBLE_EQ(s.time.safety, safety);
}
}  // namespace

TEST(ModelPresets, SceneWithoutModelTableGetsTheRecommendedModel) {
  expect_model(parse_scene(kTwoTubes, "m.toml"), "recommended", "multi", "eq2", "tapered", 0.8);
}

TEST(ModelPresets, PaperPresetGivesThePapersModel) {
  expect_model(parse_scene(kTwoTubes + "[model]\npreset = \"paper\"\n", "m.toml"), "paper", "nearest", "eq1", "hard",
               0.5);
  // and so does a command-line override of a scene that has none
  expect_model(parse_scene(kTwoTubes, "m.toml", {"model.preset=\"paper\""}), "paper", "nearest", "eq1", "hard", 0.5);
}

TEST(ModelPresets, EachKnobsOwnKeyOverridesThePreset) {
  const Scene s = parse_scene(kTwoTubes + "[vdw]\nrule = \"nearest\"\n[time]\nsafety = 0.3\n", "m.toml");
  expect_model(s, "recommended", "nearest", "eq2", "tapered", 0.3);
  const Scene p = parse_scene(kTwoTubes + "[model]\npreset = \"paper\"\n[vdw]\nenergy = \"eq2\"\n", "m.toml");
  expect_model(p, "paper", "nearest", "eq2", "hard", 0.5);
}

TEST(ModelPresets, UnknownPresetOrKeyIsRefusedNamingFileKeyAndChoices) {
  try {
    parse_scene(kTwoTubes + "[model]\npreset = \"fast\"\n", "m.toml");
    ADD_FAILURE() << "accepted an unknown preset";
  } catch (const SceneError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("m.toml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("model.preset"), std::string::npos) << msg;
    EXPECT_NE(msg.find("paper"), std::string::npos) << msg;
    EXPECT_NE(msg.find("recommended"), std::string::npos) << msg;
  }
  EXPECT_THROW(parse_scene(kTwoTubes + "[model]\nrule = \"multi\"\n", "m.toml"), SceneError);
}

TEST(ModelPresets, TheMainJobsRingIsThePapersModel) {
  // `cntdem` with no arguments reproduces Fig. 2: the built-in ring (configs/ring.toml),
  // whose own [time] safety = 0.8 overrides the preset's 0.5
  expect_model(builtin_ring_scene(), "paper", "nearest", "eq1", "hard", 0.8);
  expect_model(load_scene_file(std::string(CNTDEM_CONFIGS_DIR) + "/ring.toml"), "paper", "nearest", "eq1", "hard", 0.8);
}

TEST(ModelPresets, PresetTableMatchesTheDocumentedChoices) {
  // the two presets and their order are what docs/validation.md "Accuracy and cost" documents
  ASSERT_EQ(model_presets().size(), 2u);
  EXPECT_STREQ(model_presets()[0].name, "paper");
  EXPECT_STREQ(model_presets()[1].name, "recommended");
  EXPECT_EQ(find_model_preset("nope"), nullptr);
}
