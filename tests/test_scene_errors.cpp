// Bad scene input is refused with a message naming the file, the key and what
// is allowed; nothing crashes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "build/host_system.hpp"
#include "run/runner_impl.hpp"
#include "scene/scene.hpp"

using namespace cntdem;

namespace {

const std::string kGood =
    "[scene]\nname = \"ok\"\neffects = [\"bonds\"]\n"
    "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 10\n"
    "[[stage]]\nsteps = 10\n";

// Expects parse_scene(text) to throw a SceneError whose message contains
// every fragment.
void expect_error(const std::string& text, const std::vector<std::string>& fragments) {
  try {
    parse_scene(text, "bad.toml");
    ADD_FAILURE() << "accepted:\n" << text;
  } catch (const SceneError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("bad.toml: ", 0), 0u) << msg;
    for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
  }
}

}  // namespace

TEST(SceneErrors, GoodSceneParses) {
  const Scene s = parse_scene(kGood, "good.toml");
  EXPECT_EQ(s.tubes.size(), 1u);
  EXPECT_EQ(s.tubes[0].elements, 10);
}

TEST(SceneErrors, BuiltInAndShippedScenesParse) {
  EXPECT_NO_THROW(builtin_ring_scene());
  for (const auto& f : std::filesystem::directory_iterator(CNTDEM_CONFIGS_DIR))
    if (f.path().extension() == ".toml") EXPECT_NO_THROW(load_scene_file(f.path().string())) << f.path();
}

TEST(SceneErrors, UnknownKey) { expect_error(kGood + "[output]\nframes = 3\n", {"'output.frames'", "unknown key"}); }
TEST(SceneErrors, UnknownTopLevelKey) { expect_error(kGood + "[thermostat]\nT = 300\n", {"'thermostat'", "unknown key"}); }

TEST(SceneErrors, MissingUnit) {
  expect_error("[scene]\nname=\"x\"\neffects=[\"bonds\",\"vdw\"]\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=10\n"
               "[vdw]\nskin = 10\n[[stage]]\nsteps=1\n",
               {"'vdw.skin'", "needs a unit", "A, "});
}

TEST(SceneErrors, WrongUnit) {
  expect_error("[scene]\nname=\"x\"\neffects=[\"bonds\",\"vdw\"]\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=10\n"
               "[vdw]\nskin = \"10 ps\"\n[[stage]]\nsteps=1\n",
               {"'vdw.skin'", "unknown unit \"ps\"", "nm"});
}

TEST(SceneErrors, OutOfRangeValues) {
  expect_error("[scene]\nname=\"x\"\neffects=[\"bonds\"]\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=-3\n[[stage]]\nsteps=1\n",
               {"'tube[0].elements'", "[2, 100000000]", "-3"});
  expect_error(kGood + "[time]\nsafety = 1.5\n", {"'time.safety'", "[0.01, 1]", "1.5"});
  expect_error(kGood + "[time]\ndt = \"0 fs\"\n", {"'time.dt'", "must be in"});
  expect_error(kGood + "[time]\ndt = \"-2 fs\"\n", {"'time.dt'"});
}

TEST(SceneErrors, WrongType) {
  expect_error("[scene]\nname=\"x\"\neffects=[\"bonds\"]\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=\"ten\"\n[[stage]]\nsteps=1\n",
               {"'tube[0].elements'", "integer"});
}

TEST(SceneErrors, UnknownEffectAndOrphanSection) {
  expect_error("[scene]\nname=\"x\"\neffects=[\"bonds\",\"gravity\"]\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=10\n[[stage]]\nsteps=1\n",
               {"'scene.effects'", "gravity", "known: bonds, vdw"});
  expect_error(kGood + "[vdw]\nskin = \"5 A\"\n", {"'vdw'", "not in scene.effects"});
  expect_error(kGood + "[damping]\nlocal_alpha = 0.5\n", {"'damping.local_alpha'", "local_damping"});
}

TEST(SceneErrors, MissingPiecesAndDuplicates) {
  expect_error("[scene]\nname=\"x\"\neffects=[\"bonds\"]\n[[stage]]\nsteps=1\n", {"'tube'", "required"});
  expect_error("[scene]\nname=\"x\"\neffects=[\"bonds\"]\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=10\n", {"'stage'"});
  expect_error(kGood + "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 5\n", {"duplicate tube name"});
  expect_error(kGood + "[[group]]\nname=\"g\"\ntube=\"t\"\nelements=[3, 12]\n", {"'group[0].elements'", "< 10"});
  expect_error(kGood + "[[group]]\nname=\"g\"\ntube=\"nope\"\nelements=[0, 1]\n", {"'group[0].tube'", "nope"});
}

TEST(SceneErrors, SyntaxErrorNamesTheLine) {
  expect_error("[scene\nname = 1\n", {"line 1", "TOML syntax error"});
}

TEST(SceneErrors, UnknownPresetIsReported) {
  const Scene s = parse_scene(
      "[scene]\nname=\"x\"\neffects=[\"bonds\"]\n[[tube]]\npreset=\"nope\"\nelements=10\n[[stage]]\nsteps=1\n", "p.toml");
  EXPECT_THROW(build_system(s), std::invalid_argument);
}

TEST(SceneErrors, TimeStepAboveCriticalIsRefusedUnlessAllowed) {
  const Scene s = parse_scene(kGood + "[time]\ndt = \"30 fs\"\n", "dt.toml");
  const HostSystem h = build_system(s);
  try {
    choose_time_step(s, h);
    ADD_FAILURE() << "30 fs accepted";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("'time.dt'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("critical"), std::string::npos);
  }
  const Scene ok = parse_scene(kGood + "[time]\ndt = \"30 fs\"\nallow_above_critical = true\n", "dt.toml");
  EXPECT_DOUBLE_EQ(choose_time_step(ok, h), 0.030);
}

TEST(SceneErrors, UnusableOutputFolder) {
  const std::string file = (std::filesystem::temp_directory_path() / "cntdem_not_a_dir").string();
  std::ofstream(file) << "x";
  // a folder below a regular file can never be created (even as root)
  EXPECT_THROW(prepare_out_dir(file + "/out"), std::runtime_error);
  std::filesystem::remove(file);
}

TEST(SceneErrors, MissingFile) { EXPECT_THROW(load_scene_file("/nonexistent/scene.toml"), SceneError); }
