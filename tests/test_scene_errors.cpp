// Bad scene input is refused with a message naming the file, the key and what
// is allowed; nothing crashes.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>

#include "system/host_system.hpp"
#include "run/runner_impl.hpp"
#include "run/subprocess.hpp"
#include "scene/scene.hpp"
#include "scratch_path.hpp"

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
TEST(SceneErrors, UnknownTopLevelKey) {
  expect_error(kGood + "[thermostat]\nT = 300\n", {"'thermostat'", "unknown key"});
}

TEST(SceneErrors, MissingUnit) {
  expect_error(
      "[scene]\nname=\"x\"\neffects=[\"bonds\",\"vdw\"]\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=10\n"
      "[vdw]\nskin = 10\n[[stage]]\nsteps=1\n",
      {"'vdw.skin'", "needs a unit", "A, "});
}

TEST(SceneErrors, WrongUnit) {
  expect_error(
      "[scene]\nname=\"x\"\neffects=[\"bonds\",\"vdw\"]\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=10\n"
      "[vdw]\nskin = \"10 ps\"\n[[stage]]\nsteps=1\n",
      {"'vdw.skin'", "unknown unit \"ps\"", "nm"});
}

TEST(SceneErrors, OutOfRangeValues) {
  expect_error(
      "[scene]\nname=\"x\"\neffects=[\"bonds\"]\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=-3\n[[stage]]\nsteps=1\n",
      {"'tube[0].elements'", "[2, 100000000]", "-3"});
  expect_error(kGood + "[time]\nsafety = 1.5\n", {"'time.safety'", "[0.01, 1]", "1.5"});
  expect_error(kGood + "[time]\ndt = \"0 fs\"\n", {"'time.dt'", "must be in"});
  expect_error(kGood + "[time]\ndt = \"-2 fs\"\n", {"'time.dt'"});
}

TEST(SceneErrors, WrongType) {
  expect_error(
      "[scene]\nname=\"x\"\neffects=[\"bonds\"]\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=\"ten\"\n[[stage]]\nsteps="
      "1\n",
      {"'tube[0].elements'", "integer"});
}

TEST(SceneErrors, UnknownEffectAndOrphanSection) {
  expect_error(
      "[scene]\nname=\"x\"\neffects=[\"bonds\",\"gravity\"]\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=10\n[[stage]]"
      "\nsteps=1\n",
      {"'scene.effects'", "gravity", "known: bonds, fracture, vdw"});
  expect_error(kGood + "[vdw]\nskin = \"5 A\"\n", {"'vdw'", "not in scene.effects"});
  expect_error(kGood + "[damping]\nlocal_alpha = 0.5\n", {"'damping.local_alpha'", "local_damping"});
}

TEST(SceneErrors, MissingPiecesAndDuplicates) {
  expect_error("[scene]\nname=\"x\"\neffects=[\"bonds\"]\n[[stage]]\nsteps=1\n", {"'tube'", "required"});
  expect_error("[scene]\nname=\"x\"\neffects=[\"bonds\"]\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=10\n",
               {"'stage'"});
  expect_error(kGood + "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 5\n", {"duplicate tube name"});
  expect_error(kGood + "[[group]]\nname=\"g\"\ntube=\"t\"\nelements=[3, 12]\n", {"'group[0].elements'", "< 10"});
  expect_error(kGood + "[[group]]\nname=\"g\"\ntube=\"nope\"\nelements=[0, 1]\n", {"'group[0].tube'", "nope"});
  expect_error(
      kGood +
          "[[group]]\nname=\"g\"\ntube=\"t\"\nelements=[0, 1]\n[[group]]\nname=\"g\"\ntube=\"t\"\nelements=[2, 3]\n",
      {"'group[1].name'", "duplicate group name"});
}

TEST(SceneErrors, SyntaxErrorNamesTheLine) { expect_error("[scene\nname = 1\n", {"line 1", "TOML syntax error"}); }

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
  const Scene a = parse_scene(kGood +
                                  "[box]\nlo = [\"0 A\", \"0 A\", \"-5 nm\"]\nhi = [\"300 A\", \"20 nm\", \"5 nm\"]\n"
                                  "periodic = [\"x\", \"y\"]\n",
                              "box.toml");
  EXPECT_TRUE(a.box.given);
  EXPECT_EQ(a.box.hi[1], 200.0);
  EXPECT_EQ(a.box.lo[2], -50.0);
  EXPECT_EQ(a.box.periodic, (std::array<bool, 3>{true, true, false}));
  const Scene b = parse_scene(
      kGood + "[box]\nsize = [\"300 A\", \"200 A\", \"100 A\"]\ncenter = [\"10 A\", \"0 A\", \"0 A\"]\n", "box.toml");
  EXPECT_EQ(b.box.lo[0], -140.0);
  EXPECT_EQ(b.box.hi[0], 160.0);
  EXPECT_FALSE(b.box.any_periodic());
  EXPECT_FALSE(parse_scene(kGood, "x").box.given);
}

TEST(SceneBox, BadBoxesAreRefused) {
  expect_error(kGood + "[box]\nlo = [\"0 A\", \"0 A\", \"0 A\"]\n", {"'box.hi'", "required"});
  expect_error(kGood + "[box]\nperiodic = [\"x\"]\n", {"'box.size'", "either 'lo' and 'hi', or 'size'"});
  expect_error(kGood + "[box]\nsize = [\"300 A\", \"0 A\", \"100 A\"]\n", {"'box.size'", "along y", "positive"});
  expect_error(kGood + "[box]\nlo = [\"0 A\", \"0 A\", \"0 A\"]\nhi = [\"1 A\", \"-1 A\", \"1 A\"]\n",
               {"'box.hi'", "along y"});
  expect_error(kGood + "[box]\nsize = [300, 300, 300]\n", {"'box.size[0]'", "needs a unit"});
  expect_error(kGood + "[box]\nsize = [\"3 nm\", \"3 nm\", \"3 nm\"]\nperiodic = [\"w\"]\n",
               {"'box.periodic'", "x, y, z"});
  expect_error(kGood + "[box]\nsize = [\"3 nm\", \"3 nm\", \"3 nm\"]\nperiodic = [\"x\", \"x\"]\n",
               {"'box.periodic'", "twice"});
  expect_error(kGood + "[box]\nsize = [\"3 nm\", \"3 nm\", \"3 nm\"]\nedges = 3\n", {"'box.edges'", "unknown key"});
  // host analyses need an open box
  expect_error(
      "[scene]\nname=\"x\"\neffects=[\"bonds\"]\nanalysis=\"beam\"\n[[tube]]\npreset=\"paper-mwcnt\"\nelements=10\n"
      "[[stage]]\nsteps=1\n[box]\nsize = [\"30 nm\", \"30 nm\", \"30 nm\"]\nperiodic = [\"x\"]\n",
      {"'scene.analysis'", "periodic"});
}

TEST(SceneGenerator, KeysPerTypeAndDefaults) {
  const std::string head = "[scene]\nname=\"g\"\neffects=[\"bonds\",\"vdw\"]\n[[stage]]\nsteps=1\n";
  const Scene f = parse_scene(head + "[generator]\ntype=\"film\"\nelements=5000\npreset=\"paper-mwcnt\"\n", "g.toml");
  EXPECT_EQ(f.generator.type, GeneratorType::Film);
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
  expect_error(head + "[generator]\ntype=\"foam\"\nelements=5000\npreset=\"paper-mwcnt\"\n",
               {"'generator.type'", "film, bundle, agglomerate"});
  expect_error(head + "[generator]\ntype=\"film\"\npreset=\"paper-mwcnt\"\n", {"'generator.elements'", "required"});
  EXPECT_EQ(parse_scene(head + "[generator]\ntype=\"film\"\nelements=5000\n", "g").generator.tube.preset,
            "paper-mwcnt");
  expect_error(head + "[generator]\ntype=\"film\"\nelements=5000\npreset=\"paper-mwcnt\"\nwalls=[[5,5]]\n",
               {"'generator.preset'", "exactly one"});
  expect_error(head + "[generator]\ntype=\"film\"\nelements=5000\npreset=\"paper-mwcnt\"\ncoverage=0.9\n",
               {"'generator.coverage'", "0.5"});
  expect_error(head +
                   "[generator]\ntype=\"film\"\nelements=5000\npreset=\"paper-mwcnt\"\n"
                   "[[tube]]\npreset=\"paper-mwcnt\"\nelements=10\n",
               {"'tube'", "exclude each other"});
  expect_error(head +
                   "[generator]\ntype=\"film\"\nelements=5000\npreset=\"paper-mwcnt\"\n"
                   "[box]\nsize = [\"3 nm\", \"3 nm\", \"3 nm\"]\n",
               {"'box'", "generator sets the box"});
}

TEST(SceneOverrides, SetReplacesAddsAndIndexesBeforeValidation) {
  const Scene s = parse_scene(
      kGood, "o.toml",
      {"tube[0].elements=25", "stage[0].steps = 7", "output.h5md=false", "time.dt=2 fs", "scene.name=renamed"});
  EXPECT_EQ(s.tubes[0].elements, 25);
  EXPECT_EQ(s.stages[0].steps, 7);
  EXPECT_FALSE(s.output.h5md);          // the [output] table was created
  EXPECT_NEAR(s.time.dt, 2e-3, 1e-15);  // "2 fs": not TOML, taken as a string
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
  expect_error(kHead + tube("preset = \"paper-mwcnt\"\nelements = 5") +
                   "[[group]]\nname=\"g\"\ntube=\"tube0\"\nelements=[0,0]\n" +
                   "[[stage]]\nsteps = 10\n[[stage.action]]\ntype = \"force\"\ngroup = \"g\"\n"
                   "value = [\"1e9 eV/A\", \"0 eV/A\", \"0 eV/A\"]\n",
               {"'stage[0].action[0].value'", "within"});
  expect_error(kGood + "[output]\nframe_every = 99999999999999999999\n", {"line"});  // beyond int64: a TOML error
}

TEST(SceneErrors, NegativeOrZeroStepsAndIntervals) {
  expect_error(kHead + tube("preset = \"paper-mwcnt\"\nelements = 5") + "[[stage]]\nsteps = 0\n", {"'stage[0].steps'"});
  expect_error(kHead + tube("preset = \"paper-mwcnt\"\nelements = 5") + "[[stage]]\nsteps = -5\n",
               {"'stage[0].steps'"});
  expect_error(kGood + "[output]\nframe_every = -1\n", {"'output.frame_every'"});
  expect_error(kGood + "[output]\ncheckpoint_every = -3\n", {"'output.checkpoint_every'"});
  expect_error(kGood + "[output]\ncheckpoint = false\ncheckpoint_every = 10\n",
               {"'output.checkpoint_every'", "checkpoint = false"});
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
  expect_error(kHead + a +
                   tube("name = \"b\"\npreset = \"paper-mwcnt\"\nelements = 10\ncenter = [\"30 A\", \"0 A\", \"0 A\"]\n"
                        "direction = [-1.0, 0.0, 0.0]") +
                   kStage,
               {"'tube[1].center'"});
  // crossing tubes and tubes end to end are allowed
  EXPECT_NO_THROW(parse_scene(
      kHead + a + tube("name = \"b\"\npreset = \"paper-mwcnt\"\nelements = 10\ndirection = [0.0, 1.0, 0.0]") + kStage,
      "ok.toml"));
  EXPECT_NO_THROW(parse_scene(
      kHead + a + tube("name = \"b\"\npreset = \"paper-mwcnt\"\nelements = 10\ncenter = [\"60 A\", \"0 A\", \"0 A\"]") +
          kStage,
      "ok.toml"));
}

TEST(SceneErrors, ConflictingConstraintsOnOverlappingGroups) {
  const std::string groups = tube("name = \"t\"\npreset = \"paper-mwcnt\"\nelements = 10") +
                             "[[group]]\nname = \"left\"\ntube = \"t\"\nelements = [0, 4]\n"
                             "[[group]]\nname = \"mid\"\ntube = \"t\"\nelements = [3, 6]\n";
  auto stage = [](const std::string& a1, const std::string& a2) {
    return "[[stage]]\nsteps = 10\n[[stage.action]]\n" + a1 + "\n[[stage.action]]\n" + a2 + "\n";
  };
  expect_error(kHead + groups +
                   stage("type = \"fix\"\ngroup = \"left\"",
                         "type = \"velocity\"\ngroup = \"mid\"\nvalue = [\"1 A/ps\", \"0 A/ps\", \"0 A/ps\"]"),
               {"'stage[0].action[1]'", "translation of elements 3..4", "stage[0].action[0] (fix)"});
  // different degrees of freedom, or loads, do not conflict
  EXPECT_NO_THROW(parse_scene(
      kHead + groups +
          stage("type = \"fix\"\ngroup = \"left\"\ndofs = \"translation\"",
                "type = \"angular_velocity\"\ngroup = \"mid\"\nvalue = [\"1 rad/ps\", \"0 rad/ps\", \"0 rad/ps\"]"),
      "ok.toml"));
  EXPECT_NO_THROW(
      parse_scene(kHead + groups +
                      stage("type = \"fix\"\ngroup = \"left\"",
                            "type = \"force\"\ngroup = \"mid\"\nvalue = [\"1 eV/A\", \"0 eV/A\", \"0 eV/A\"]"),
                  "ok.toml"));
  // the bend drive holds its whole tube
  expect_error(kHead + groups +
                   stage("type = \"bend_loop\"\ntube = \"t\"\noverlap = \"0 A\"\nlayer_gap = \"24 A\"",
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

// ---- hostile and unlucky input (issue 12) ------------------------------------

namespace {

// The message of the SceneError that load_scene_file(path) throws ("" if none).
std::string load_error(const std::string& path, const std::vector<std::string>& overrides = {}) {
  try {
    load_scene_file(path, overrides);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

// The message of the SceneError that parse_scene(kGood, ..., {set}) throws ("" if none).
std::string set_error(const std::string& set) {
  try {
    parse_scene(kGood, "o.toml", {set});
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

struct ScratchDir {
  std::string path = cntdem::testing_support::scratch_path("scene_input");
  ScratchDir() { std::filesystem::create_directories(path); }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::permissions(path + "/unreadable.toml", std::filesystem::perms::owner_all, ec);
    std::filesystem::remove_all(path, ec);
  }
};

}  // namespace

TEST(SceneInput, FolderIsRefusedWithTheCause) {
  ScratchDir d;
  const std::string msg = load_error(d.path);
  EXPECT_NE(msg.find(d.path + ": 'file': is a folder"), std::string::npos) << msg;
}

// A FIFO with no writer would block an open() for reading for ever, and a
// writer could feed it without end: it must be refused at once.
TEST(SceneInput, FifoIsRefusedAtOnce) {
  ScratchDir d;
  const std::string fifo = d.path + "/scene.toml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto result = std::async(std::launch::async, [&] { return load_error(fifo); });
  if (result.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    // unblock the reader (a writer that closes at once gives it end of file)
    const int fd = ::open(fifo.c_str(), O_WRONLY);
    if (fd >= 0) ::close(fd);
    ADD_FAILURE() << "load_scene_file blocked on a FIFO";
  }
  const std::string msg = result.get();
  EXPECT_NE(msg.find("not a regular file (it is a FIFO)"), std::string::npos) << msg;
}

TEST(SceneInput, DeviceIsRefused) {
  const std::string msg = load_error("/dev/zero");
  EXPECT_NE(msg.find("/dev/zero: 'file': is not a regular file (it is a device)"), std::string::npos) << msg;
}

TEST(SceneInput, FileOverTheLimitIsRefusedUnread) {
  ScratchDir d;
  const std::string big = d.path + "/big.toml";
  std::ofstream(big).close();
  std::filesystem::resize_file(big, kMaxSceneFileBytes + 1);  // sparse: takes no disk space
  const std::string msg = load_error(big);
  EXPECT_NE(msg.find(std::to_string(kMaxSceneFileBytes + 1) + " bytes"), std::string::npos) << msg;
  EXPECT_NE(msg.find("at most 64 MiB"), std::string::npos) << msg;
}

TEST(SceneInput, MissingFileSaysSo) {
  std::string msg = load_error("/nonexistent/scene.toml");
  EXPECT_NE(msg.find("/nonexistent/scene.toml: 'file': cannot open the scene file: it does not exist"),
            std::string::npos)
      << msg;
  msg = load_error("/etc/passwd/scene.toml");  // a file where a folder should be
  EXPECT_NE(msg.find("a part of the path is not a folder"), std::string::npos) << msg;
}

TEST(SceneInput, UnreadableFileSaysSo) {
  if (::geteuid() == 0) GTEST_SKIP() << "running as root: permission checks pass";
  ScratchDir d;
  const std::string f = d.path + "/unreadable.toml";
  std::ofstream(f) << kGood;
  std::filesystem::permissions(f, std::filesystem::perms::none);
  const std::string msg = load_error(f);
  EXPECT_NE(msg.find("it is not readable (permission denied)"), std::string::npos) << msg;
}

TEST(SceneInput, RegularFileStillLoads) {
  ScratchDir d;
  const std::string f = d.path + "/ok.toml";
  std::ofstream(f) << kGood;
  EXPECT_EQ(load_scene_file(f, {"tube[0].elements=12"}).tubes[0].elements, 12);
}

// A newline in --set used to start a new TOML line: what followed was taken in
// as another key or silently dropped.
TEST(SceneInput, SetWithANewlineIsRefused) {
  std::string msg = set_error("scene.name=\"a\"\nstage[0].steps=5");
  EXPECT_NE(msg.find("contains a newline at character 15"), std::string::npos) << msg;
  EXPECT_NE(msg.find("one line"), std::string::npos) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << "the message itself must stay one line: " << msg;
  EXPECT_NE(set_error("scene.name=a\r").find("carriage return"), std::string::npos);
  EXPECT_NE(set_error(std::string("scene.name=a") + '\0' + "b").find("U+0000"), std::string::npos);
  EXPECT_NE(set_error("stage[0].steps=\t5").find("a tab"), std::string::npos);
}

TEST(SceneInput, SetWhoseValueIsADocumentIsRefused) {
  for (const char* doc : {"stage[0].steps=5\nscene.name = \"x\"", "stage[0].steps=5\r\n[output]\nh5md = false",
                          "scene.name=\"a\"\n\n[[stage]]\nsteps = 3"}) {
    const std::string msg = set_error(doc);
    EXPECT_NE(msg.find("'--set "), std::string::npos) << msg;
    EXPECT_NE(msg.find("one line"), std::string::npos) << msg;
  }
  // a value that is no TOML stays one string, whatever it holds
  EXPECT_EQ(parse_scene(kGood, "o.toml", {"scene.description=x = 4 [y]"}).description, "x = 4 [y]");
  EXPECT_NE(set_error("scene.description=\xff").find("not valid UTF-8"), std::string::npos);
}

// DIR/scene.toml of a run holds the overrides applied: read again, it is the same scene.
TEST(SceneInput, SceneAsRunReproducesTheOverrides) {
  const Scene a = parse_scene(kGood, "o.toml",
                              {"tube[0].elements=25", "stage[0].steps = 7", "time.safety=0.4", "scene.name=renamed",
                               "scene.description=it's \"quoted\" # not a comment"});
  const Scene b = parse_scene(a.text, "out/renamed/scene.toml");
  EXPECT_EQ(b.name, "renamed");
  EXPECT_EQ(b.description, "it's \"quoted\" # not a comment");
  EXPECT_EQ(b.tubes[0].elements, 25);
  EXPECT_EQ(b.stages[0].steps, 7);
  EXPECT_EQ(b.time.safety, 0.4);
  EXPECT_TRUE(b.overrides.empty());
  // a source name with a newline cannot break the comment line that records the overrides
  EXPECT_NO_THROW(parse_scene(parse_scene(kGood, "a\nb = 1.toml", {"stage[0].steps=3"}).text, "again"));
}

// walls = [[1,0]] used to fail at run time as a 'vdw.taper_width' problem: the
// tube is so thin that its vdW well lies beyond its own cutoff.
TEST(SceneInput, ThinTubesNameTheirWalls) {
  const std::string vdw = "[scene]\nname = \"ok\"\neffects = [\"bonds\", \"vdw\"]\n";
  for (const char* w : {"[[1,0]]", "[[1,1]]", "[[3,0]]"}) {
    try {
      parse_scene(vdw + tube(std::string("walls = ") + w + "\nelements = 5") + kStage, "bad.toml");
      ADD_FAILURE() << w << " accepted";
    } catch (const SceneError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("'tube[0].walls'"), std::string::npos) << msg;
      EXPECT_NE(msg.find("the vdW well lies beyond the cutoff"), std::string::npos) << msg;
      EXPECT_EQ(msg.find("taper_width'"), std::string::npos) << msg;
    }
  }
  // the default taper does not fit such a tube: still the walls, with the ways out
  expect_error(vdw + tube("walls = [[4,0]]\nelements = 5") + kStage,
               {"'tube[0].walls'", "by default (20% of the cutoff)", "vdw.taper_width below", "vdw.cutoff = \"hard\""});
  // ... and with a hard cutoff it runs, as does a thin tube without vdW
  EXPECT_NO_THROW(
      parse_scene(vdw + tube("walls = [[4,0]]\nelements = 5") + kStage + "[vdw]\ncutoff = \"hard\"\n", "ok"));
  EXPECT_NO_THROW(parse_scene(kHead + tube("walls = [[1,0]]\nelements = 5") + kStage, "ok"));
  // a taper width given too wide for a tube with room for a taper is the width's
  // fault, named 'vdw.taper_width' when the model is built (test_vdw_models)
  EXPECT_NO_THROW(
      parse_scene(vdw + tube("walls = [[5,5]]\nelements = 5") + kStage + "[vdw]\ntaper_width = \"7 A\"\n", "ok"));
  EXPECT_NO_THROW(
      parse_scene(vdw + tube("walls = [[2,2]]\nelements = 5") + kStage + "[vdw]\ntaper_width = \"0.4 A\"\n", "ok"));
  // the widest tube is fine
  EXPECT_NO_THROW(parse_scene(vdw + tube("walls = [[200,200]]\nelements = 5") + kStage, "ok"));
  expect_error(vdw + "[[stage]]\nsteps=1\n[generator]\ntype=\"bundle\"\nelements=500\nwalls=[[1,0]]\n",
               {"'generator.walls'"});
}

// Many cells per element make the elements long against their radius: the
// bond's shear turns them faster than the critical step covers. The run used
// to blow up within steps, blamed on the time step.
TEST(SceneInput, CoarseElementsNameCellsPerElement) {
  const std::string t = tube("walls = [[5,5]]\ncells_per_element = 64\nelements = 5");
  // measured for (5,5) at 0.8 x the critical step: 16 cells run, 17 blow up
  expect_error(kHead + t + kStage,
               {"'tube[0].cells_per_element'", "64 cells per element", "at most 15 cells", "time.safety <="});
  EXPECT_NO_THROW(parse_scene(kHead + tube("walls = [[5,5]]\ncells_per_element = 15\nelements = 5") + kStage, "ok"));
  expect_error(kHead + tube("walls = [[5,5]]\ncells_per_element = 17\nelements = 5") + kStage,
               {"'tube[0].cells_per_element'"});
  // with local damping both the step and the limit shrink by sqrt(1 + alpha): 16 cells blew up
  expect_error("[scene]\nname = \"ok\"\neffects = [\"bonds\", \"local_damping\"]\n" +
                   tube("walls = [[5,5]]\ncells_per_element = 16\nelements = 5") + kStage,
               {"'tube[0].cells_per_element'", "(with local damping)", "at most 15 cells"});
  expect_error(kHead + t + kStage + "[time]\ndt = \"150 fs\"\n", {"'time.dt'", "tube[0]", "use dt <= 100.7 fs"});
  EXPECT_NO_THROW(parse_scene(kHead + t + kStage + "[time]\ndt = \"150 fs\"\nallow_above_critical = true\n", "ok"));
  EXPECT_NO_THROW(parse_scene(kHead + t + kStage + "[time]\nsafety = 0.1\n", "ok"));
  EXPECT_NO_THROW(parse_scene(kHead + tube("walls = [[5,5]]\ncells_per_element = 10\nelements = 5") + kStage, "ok"));
  EXPECT_NO_THROW(parse_scene(kHead + tube("walls = [[5,5]]\ncells_per_element = 1\nelements = 5") + kStage, "ok"));
  EXPECT_NO_THROW(
      parse_scene(kHead + tube("preset = \"paper-mwcnt\"\ncells_per_element = 8\nelements = 5") + kStage, "ok"));
  expect_error(kHead + tube("walls = [[5,5]]\ncells_per_element = 65\nelements = 5") + kStage,
               {"'tube[0].cells_per_element'", "[1, 64]"});
}

TEST(SceneInput, DifferentTubeTypesNameTheKeyThatDiffers) {
  const std::string vdw = "[scene]\nname = \"ok\"\neffects = [\"bonds\", \"vdw\"]\n";
  expect_error(vdw + tube("name=\"a\"\npreset = \"paper-mwcnt\"\nelements = 5") +
                   tube("name=\"b\"\nwalls = [[5,5]]\nelements = 5\ncenter = [\"0 A\", \"60 A\", \"0 A\"]") + kStage,
               {"'tube[1].walls'", "differs from tube[0]"});
  expect_error(vdw + tube("name=\"a\"\npreset = \"paper-mwcnt\"\nelements = 5") +
                   tube("name=\"b\"\npreset = \"paper-mwcnt\"\ncells_per_element = 3\nelements = 5\ncenter = [\"0 A\", "
                        "\"60 A\", \"0 A\"]") +
                   kStage,
               {"'tube[1].cells_per_element'"});
}

// ---- helper programs: no shell ------------------------------------------------

TEST(Subprocess, ArgumentsReachTheProgramVerbatim) {
  ScratchDir d;
  const std::string odd = d.path + "/o';touch PWNED;'$(touch PWNED2)";
  std::string why;
  // /bin/sh here is the program under test's stand-in: it sees the argument as $1
  EXPECT_EQ(run_program({"/bin/sh", "-c", "[ \"$1\" = \"$2\" ] && touch \"$1\"", "sh", odd, odd}, false, &why), 0)
      << why;
  EXPECT_TRUE(std::filesystem::exists(odd));
  EXPECT_FALSE(std::filesystem::exists("PWNED"));
  EXPECT_FALSE(std::filesystem::exists(d.path + "/PWNED2"));
}

TEST(Subprocess, ReportsHowTheProgramEnded) {
  std::string why;
  EXPECT_EQ(run_program({"/bin/sh", "-c", "exit 3"}, true, &why), 3);
  EXPECT_EQ(why, "/bin/sh exited with status 3");
  EXPECT_EQ(run_program({"/bin/sh", "-c", "kill -9 $$"}, true, &why), 128 + 9);
  EXPECT_NE(why.find("was ended by signal 9"), std::string::npos) << why;
  EXPECT_EQ(run_program({"/nonexistent/program"}, true, &why), -1);
  EXPECT_NE(why.find("/nonexistent/program could not be started"), std::string::npos) << why;
  EXPECT_EQ(run_program({"no-such-program-cntdem"}, true, &why), -1);
  EXPECT_NE(why.find("not found"), std::string::npos) << why;
  EXPECT_EQ(run_program({"sh", "-c", "exit 0"}, true, &why), 0);  // found in PATH
  EXPECT_EQ(path_argument("-x/fig3.csv"), "./-x/fig3.csv");
  EXPECT_EQ(path_argument("/abs/-x"), "/abs/-x");
}
