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
  expect_error(kGood + "[[group]]\nname=\"g\"\ntube=\"t\"\nelements=[0, 1]\n[[group]]\nname=\"g\"\ntube=\"t\"\nelements=[2, 3]\n",
               {"'group[1].name'", "duplicate group name"});
}

TEST(SceneErrors, SyntaxErrorNamesTheLine) {
  expect_error("[scene\nname = 1\n", {"line 1", "TOML syntax error"});
}

TEST(SceneErrors, UnknownPresetIsReported) {
  expect_error("[scene]\nname=\"x\"\neffects=[\"bonds\"]\n[[tube]]\npreset=\"nope\"\nelements=10\n[[stage]]\nsteps=1\n",
               {"'tube[0].preset'", "unknown tube preset 'nope'", "paper-mwcnt"});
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

// ---- [box], [generator], --set ---------------------------------------------

TEST(SceneBox, CornersOrSizeAndPeriodicAxes) {
  const Scene a = parse_scene(kGood + "[box]\nlo = [\"0 A\", \"0 A\", \"-5 nm\"]\nhi = [\"300 A\", \"20 nm\", \"5 nm\"]\n"
                                      "periodic = [\"x\", \"y\"]\n", "box.toml");
  EXPECT_TRUE(a.box.given);
  EXPECT_EQ(a.box.hi[1], 200.0);
  EXPECT_EQ(a.box.lo[2], -50.0);
  EXPECT_EQ(a.box.periodic, (std::array<bool, 3>{true, true, false}));
  const Scene b = parse_scene(kGood + "[box]\nsize = [\"300 A\", \"200 A\", \"100 A\"]\ncenter = [\"10 A\", \"0 A\", \"0 A\"]\n",
                              "box.toml");
  EXPECT_EQ(b.box.lo[0], -140.0);
  EXPECT_EQ(b.box.hi[0], 160.0);
  EXPECT_FALSE(b.box.any_periodic());
  EXPECT_FALSE(parse_scene(kGood, "x").box.given);
}

TEST(SceneBox, BadBoxesAreRefused) {
  expect_error(kGood + "[box]\nlo = [\"0 A\", \"0 A\", \"0 A\"]\n", {"'box.hi'", "required"});
  expect_error(kGood + "[box]\nperiodic = [\"x\"]\n", {"'box.size'", "either 'lo' and 'hi', or 'size'"});
  expect_error(kGood + "[box]\nsize = [\"300 A\", \"0 A\", \"100 A\"]\n", {"'box.size'", "along y", "positive"});
  expect_error(kGood + "[box]\nlo = [\"0 A\", \"0 A\", \"0 A\"]\nhi = [\"1 A\", \"-1 A\", \"1 A\"]\n", {"'box.hi'", "along y"});
  expect_error(kGood + "[box]\nsize = [300, 300, 300]\n", {"'box.size[0]'", "needs a unit"});
  expect_error(kGood + "[box]\nsize = [\"3 nm\", \"3 nm\", \"3 nm\"]\nperiodic = [\"w\"]\n", {"'box.periodic'", "x, y, z"});
  expect_error(kGood + "[box]\nsize = [\"3 nm\", \"3 nm\", \"3 nm\"]\nperiodic = [\"x\", \"x\"]\n", {"'box.periodic'", "twice"});
  expect_error(kGood + "[box]\nsize = [\"3 nm\", \"3 nm\", \"3 nm\"]\nedges = 3\n", {"'box.edges'", "unknown key"});
  // host analyses need an open box
  expect_error("[scene]\nname=\"x\"\neffects=[\"bonds\"]\nanalysis=\"beam\"\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=10\n"
               "[[stage]]\nsteps=1\n[box]\nsize = [\"30 nm\", \"30 nm\", \"30 nm\"]\nperiodic = [\"x\"]\n",
               {"'scene.analysis'", "periodic"});
}

TEST(SceneGenerator, KeysPerTypeAndDefaults) {
  const std::string head = "[scene]\nname=\"g\"\neffects=[\"bonds\",\"vdw\"]\n[[stage]]\nsteps=1\n";
  const Scene f = parse_scene(head + "[generator]\ntype=\"film\"\nelements=5000\npreset=\"paper-mwcnt\"\n", "g.toml");
  EXPECT_EQ(f.generator.type, "film");
  EXPECT_EQ(f.generator.elements, 5000);
  EXPECT_EQ(f.generator.seed, 1u);
  EXPECT_EQ(f.generator.tube_elements, 50);
  EXPECT_EQ(f.generator.layers, 4);
  EXPECT_EQ(f.generator.coverage, 0.25);
  EXPECT_TRUE(f.tubes.empty());
  const Scene b = parse_scene(head + "[generator]\ntype=\"bundle\"\nelements=5000\nwalls=[[5,5],[10,10]]\n", "g.toml");
  EXPECT_EQ(b.generator.tube_elements, 25);
  EXPECT_EQ(b.generator.tube.walls.size(), 2u);
  // keys of another generator type are unknown here
  const std::string bad = head + "[generator]\ntype=\"bundle\"\nelements=5000\npreset=\"paper-mwcnt\"\nlayers=3\n";
  expect_error(bad, {"'generator.layers'", "unknown key"});
  expect_error(head + "[generator]\ntype=\"foam\"\nelements=5000\npreset=\"paper-mwcnt\"\n", {"'generator.type'", "film, bundle, agglomerate"});
  expect_error(head + "[generator]\ntype=\"film\"\npreset=\"paper-mwcnt\"\n", {"'generator.elements'", "required"});
  EXPECT_EQ(parse_scene(head + "[generator]\ntype=\"film\"\nelements=5000\n", "g").generator.tube.preset, "paper-mwcnt");
  expect_error(head + "[generator]\ntype=\"film\"\nelements=5000\npreset=\"paper-mwcnt\"\nwalls=[[5,5]]\n",
               {"'generator.preset'", "exactly one"});
  expect_error(head + "[generator]\ntype=\"film\"\nelements=5000\npreset=\"paper-mwcnt\"\ncoverage=0.9\n", {"'generator.coverage'", "0.5"});
  expect_error(head + "[generator]\ntype=\"film\"\nelements=5000\npreset=\"paper-mwcnt\"\n"
                      "[[tube]]\npreset=\"paper-mwcnt\"\nelements=10\n", {"'tube'", "exclude each other"});
  expect_error(head + "[generator]\ntype=\"film\"\nelements=5000\npreset=\"paper-mwcnt\"\n"
                      "[box]\nsize = [\"3 nm\", \"3 nm\", \"3 nm\"]\n", {"'box'", "generator sets the box"});
}

TEST(SceneOverrides, SetReplacesAddsAndIndexesBeforeValidation) {
  const Scene s = parse_scene(kGood, "o.toml",
                              {"tube[0].elements=25", "stage[0].steps = 7", "output.h5md=false", "time.dt=2 fs",
                               "scene.name=renamed"});
  EXPECT_EQ(s.tubes[0].elements, 25);
  EXPECT_EQ(s.stages[0].steps, 7);
  EXPECT_FALSE(s.output.h5md);                 // the [output] table was created
  EXPECT_NEAR(s.time.dt, 2e-3, 1e-15);         // "2 fs": not TOML, taken as a string
  EXPECT_EQ(s.name, "renamed");
  EXPECT_EQ(s.overrides.size(), 5u);
  // the scene as run records the overrides and the overridden values
  EXPECT_NE(s.text.find("--set tube[0].elements=25"), std::string::npos) << s.text;
  EXPECT_EQ(parse_scene(s.text, "again").tubes[0].elements, 25);
  EXPECT_EQ(parse_scene(kGood, "o.toml").text, kGood);  // no overrides: the file as written
}

TEST(SceneOverrides, BadOverridesAreRefused) {
  auto expect = [](const std::string& set, const std::vector<std::string>& fragments) {
    try {
      parse_scene(kGood, "o.toml", {set});
      ADD_FAILURE() << "accepted --set " << set;
    } catch (const SceneError& e) {
      for (const auto& f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
    }
  };
  expect("tube[0].elements", {"'--set tube[0].elements'", "section.key=value"});
  expect("tube[3].elements=4", {"no table entry [3]"});
  expect("scene.name.first=4", {"'name' is not a table"});
  expect("tube[0].elemnts=4", {"'tube[0].elemnts'", "unknown key"});  // validation names the key
  expect("tube[0].elements=\"ten\"", {"'tube[0].elements'", "integer"});
}

// ---- more bad input (stability issue: "bad input") -------------------------

namespace {
const std::string kHead = "[scene]\nname = \"ok\"\neffects = [\"bonds\"]\n";
std::string tube(const std::string& body) { return "[[tube]]\n" + body + "\n"; }
const std::string kStage = "[[stage]]\nsteps = 10\n";
}  // namespace

TEST(SceneErrors, EmptyTubes) {
  for (const char* n : {"0", "1", "-1"})
    expect_error(kHead + tube(std::string("preset = \"paper-mwcnt\"\nelements = ") + n) + kStage,
                 {"'tube[0].elements'", "[2, 100000000]"});
  expect_error(kHead + tube("preset = \"paper-mwcnt\"") + kStage, {"'tube[0].elements'", "required"});
}

TEST(SceneErrors, NonPhysicalTubeParameters) {
  // a chirality far out of range is checked before it is narrowed to int
  expect_error(kHead + tube("walls = [[4294967301, 0]]\nelements = 5") + kStage, {"'tube[0].walls'", "1 <= n <= 200"});
  expect_error(kHead + tube("walls = [[5, 6]]\nelements = 5") + kStage, {"'tube[0].walls'", "0 <= m <= n"});
  expect_error(kHead + tube("walls = [[5, 5], [10, 0]]\nelements = 5") + kStage, {"'tube[0].walls'", "commensurate"});
  expect_error(kHead + tube("walls = [[5, 5], [5, 5]]\nelements = 5") + kStage, {"'tube[0].walls'", "same radius"});
  expect_error(kHead + tube("walls = [[5, 5]]\ncells_per_element = 0\nelements = 5") + kStage,
               {"'tube[0].cells_per_element'", "[1, 64]"});
  expect_error(kHead + tube("walls = []\nelements = 5") + kStage, {"'tube[0].walls'"});
}

TEST(SceneErrors, NonFiniteAndHugeValues) {
  expect_error(kGood + "[time]\nsafety = nan\n", {"'time.safety'", "nan"});
  expect_error(kGood + "[time]\nsafety = inf\n", {"'time.safety'"});
  expect_error(kGood + "[time]\ndt = \"nan fs\"\n", {"'time.dt'"});
  expect_error(kGood + "[time]\ndt = \"1e999 fs\"\n", {"'time.dt'"});
  expect_error(kHead + tube("preset = \"paper-mwcnt\"\nelements = 5\ndirection = [nan, 0.0, 0.0]") + kStage,
               {"'tube[0].direction'", "finite"});
  expect_error(kHead + tube("preset = \"paper-mwcnt\"\nelements = 5\ndirection = [0.0, 0.0, 0.0]") + kStage,
               {"'tube[0].direction'", "nonzero"});
  expect_error(kHead + tube("preset = \"paper-mwcnt\"\nelements = 5\ncenter = [\"1e12 A\", \"0 A\", \"0 A\"]") + kStage,
               {"'tube[0].center'", "mm"});
  expect_error(kHead + tube("preset = \"paper-mwcnt\"\nelements = 5") + "[[group]]\nname=\"g\"\ntube=\"tube0\"\nelements=[0,0]\n" +
                   "[[stage]]\nsteps = 10\n[[stage.action]]\ntype = \"force\"\ngroup = \"g\"\n"
                   "value = [\"1e9 eV/A\", \"0 eV/A\", \"0 eV/A\"]\n",
               {"'stage[0].action[0].value'", "within"});
  expect_error(kGood + "[output]\nframe_every = 99999999999999999999\n", {"line"});  // beyond int64: a TOML error
}

TEST(SceneErrors, NegativeOrZeroStepsAndIntervals) {
  expect_error(kHead + tube("preset = \"paper-mwcnt\"\nelements = 5") + "[[stage]]\nsteps = 0\n", {"'stage[0].steps'"});
  expect_error(kHead + tube("preset = \"paper-mwcnt\"\nelements = 5") + "[[stage]]\nsteps = -5\n", {"'stage[0].steps'"});
  expect_error(kGood + "[output]\nframe_every = -1\n", {"'output.frame_every'"});
  expect_error(kGood + "[output]\ncheckpoint_every = -3\n", {"'output.checkpoint_every'"});
  expect_error(kGood + "[output]\ncheckpoint = false\ncheckpoint_every = 10\n", {"'output.checkpoint_every'", "checkpoint = false"});
}

TEST(SceneErrors, SceneNameMustNameAFolder) {
  for (const char* bad : {"../escape", "a/b", ".hidden", "", "with space"})
    expect_error(std::string("[scene]\nname = \"") + bad + "\"\neffects = [\"bonds\"]\n" +
                     tube("preset = \"paper-mwcnt\"\nelements = 5") + kStage,
                 {"'scene.name'", "output folder"});
}

TEST(SceneErrors, TubesOnTopOfEachOther) {
  const std::string a = tube("name = \"a\"\npreset = \"paper-mwcnt\"\nelements = 10");
  expect_error(kHead + a + tube("name = \"b\"\npreset = \"paper-mwcnt\"\nelements = 4") + kStage,
               {"'tube[1].center'", "tube \"b\" lies on the axis of tube \"a\""});
  // along the same axis but overlapping in length, and anti-parallel
  expect_error(kHead + a + tube("name = \"b\"\npreset = \"paper-mwcnt\"\nelements = 10\ncenter = [\"30 A\", \"0 A\", \"0 A\"]\n"
                                "direction = [-1.0, 0.0, 0.0]") + kStage,
               {"'tube[1].center'"});
  // crossing tubes and tubes end to end are allowed
  EXPECT_NO_THROW(parse_scene(kHead + a + tube("name = \"b\"\npreset = \"paper-mwcnt\"\nelements = 10\ndirection = [0.0, 1.0, 0.0]") +
                                  kStage, "ok.toml"));
  EXPECT_NO_THROW(parse_scene(kHead + a + tube("name = \"b\"\npreset = \"paper-mwcnt\"\nelements = 10\ncenter = [\"60 A\", \"0 A\", \"0 A\"]") +
                                  kStage, "ok.toml"));
}

TEST(SceneErrors, ConflictingConstraintsOnOverlappingGroups) {
  const std::string groups = tube("name = \"t\"\npreset = \"paper-mwcnt\"\nelements = 10") +
                             "[[group]]\nname = \"left\"\ntube = \"t\"\nelements = [0, 4]\n"
                             "[[group]]\nname = \"mid\"\ntube = \"t\"\nelements = [3, 6]\n";
  auto stage = [](const std::string& a1, const std::string& a2) {
    return "[[stage]]\nsteps = 10\n[[stage.action]]\n" + a1 + "\n[[stage.action]]\n" + a2 + "\n";
  };
  expect_error(kHead + groups + stage("type = \"fix\"\ngroup = \"left\"",
                                      "type = \"velocity\"\ngroup = \"mid\"\nvalue = [\"1 A/ps\", \"0 A/ps\", \"0 A/ps\"]"),
               {"'stage[0].action[1]'", "translation of elements 3..4", "stage[0].action[0] (fix)"});
  // different degrees of freedom, or loads, do not conflict
  EXPECT_NO_THROW(parse_scene(kHead + groups + stage("type = \"fix\"\ngroup = \"left\"\ndofs = \"translation\"",
                                                     "type = \"angular_velocity\"\ngroup = \"mid\"\nvalue = [\"1 rad/ps\", \"0 rad/ps\", \"0 rad/ps\"]"),
                              "ok.toml"));
  EXPECT_NO_THROW(parse_scene(kHead + groups + stage("type = \"fix\"\ngroup = \"left\"",
                                                     "type = \"force\"\ngroup = \"mid\"\nvalue = [\"1 eV/A\", \"0 eV/A\", \"0 eV/A\"]"),
                              "ok.toml"));
  // the bend drive holds its whole tube
  expect_error(kHead + groups + stage("type = \"bend_loop\"\ntube = \"t\"\noverlap = \"0 A\"\nlayer_gap = \"24 A\"",
                                      "type = \"fix\"\ngroup = \"mid\"\ndofs = \"rotation\""),
               {"'stage[0].action[1]'", "bend_loop"});
}

TEST(SceneErrors, DuplicatedSectionsAndKeys) {
  expect_error(kGood + "[time]\nsafety = 0.5\n[time]\nsafety = 0.4\n", {"TOML syntax error"});
  expect_error(kGood + "[output]\nframe_every = 3\nframe_every = 4\n", {"TOML syntax error"});
}

TEST(SceneErrors, SceneFileIsAFolder) {
  try {
    load_scene_file(std::filesystem::temp_directory_path().string());
    ADD_FAILURE();
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("is a folder"), std::string::npos) << e.what();
  }
}

