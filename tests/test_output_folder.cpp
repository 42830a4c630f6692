// Output folders and what a run does to them before it starts: missing
// parents are created, a read-only folder is refused before any work, a bad
// protocol is refused before the folder is even created, and a previous run
// in the folder is kept (moved to previous.N), never overwritten.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "paper_scene.hpp"
#include "run/runner.hpp"
#include "run/runner_impl.hpp"
#include "scene/scene.hpp"
#include "scratch_path.hpp"

using namespace cntdem;

namespace {
const std::string kGood =
    "[scene]\nname = \"ok\"\neffects = [\"bonds\"]\n"
    "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 10\n"
    "[[stage]]\nsteps = 10\n";
const std::string kHead = "[scene]\nname = \"ok\"\neffects = [\"bonds\"]\n";
std::string tube(const std::string& body) { return "[[tube]]\n" + body + "\n"; }
}  // namespace

// A bend whose overlap exceeds the tube is refused before the run starts.
TEST(OutputFolder, BadProtocolIsRefusedBeforeAnyOutput) {
  const Scene sc = parse_paper_scene(kHead + tube("name = \"t\"\npreset = \"paper-mwcnt\"\nelements = 10") +
                                         "[[stage]]\nsteps = 10\n[[stage.action]]\ntype = \"bend_loop\"\ntube = \"t\"\n"
                                         "overlap = \"1 um\"\nlayer_gap = \"24 A\"\n",
                                     "bend.toml");
  const std::string dir = testing_support::scratch_path("bad_protocol");
  std::filesystem::remove_all(dir);
  RunOptions o;
  o.out_dir = dir;
  o.backend = "serial";
  o.quiet = true;
  try {
    run_scene(sc, o);
    ADD_FAILURE();
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("overlap"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir));  // not even created
}

// ---- output folders ----------------------------------------------------------

TEST(OutputFolder, MissingParentsAreCreated) {
  const auto base = std::filesystem::path(testing_support::scratch_path("parents"));
  std::filesystem::remove_all(base);
  const std::string dir = (base / "a" / "b" / "c").string();
  EXPECT_NO_THROW(prepare_out_dir(dir));
  EXPECT_TRUE(std::filesystem::is_directory(dir));
  std::filesystem::remove_all(base);
}

TEST(OutputFolder, ReadOnlyFolderIsRefusedBeforeTheRun) {
  // /proc/self exists and takes no new files, even for root
  try {
    prepare_out_dir("/proc/self");
    ADD_FAILURE() << "/proc/self accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'/proc/self'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not writable"), std::string::npos) << e.what();
  }
  if (geteuid() != 0) {  // permission bits only bind other users
    const auto dir = std::filesystem::path(testing_support::scratch_path("readonly"));
    std::filesystem::create_directories(dir);
    std::filesystem::permissions(dir, std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
    EXPECT_THROW(prepare_out_dir(dir.string()), std::runtime_error);
    std::filesystem::permissions(dir, std::filesystem::perms::owner_all);
    std::filesystem::remove_all(dir);
  }
}

// --out pointing at a previous run: its files move to previous.N untouched.
TEST(OutputFolder, PreviousRunIsKept) {
  const Scene sc = parse_paper_scene(kGood, "good.toml");
  const auto dir = std::filesystem::path(testing_support::scratch_path("previous"));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "run.json") << "{\"old\": true}\n";
  std::ofstream(dir / "notes.txt") << "mine\n";
  RunOptions o;
  o.out_dir = dir.string();
  o.backend = "serial";
  o.quiet = true;
  o.plots = false;
  const auto rec = run_scene(sc, o);
  EXPECT_EQ(rec["previous_run_kept_in"], (dir / "previous.1").string());
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir / "previous.1" / "run.json"))["old"], true);
  EXPECT_TRUE(std::filesystem::exists(dir / "notes.txt"));  // not a run file: left alone
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir / "run.json"))["status"], "completed");
  run_scene(sc, o);  // and again: previous.2
  EXPECT_TRUE(std::filesystem::exists(dir / "previous.2" / "trajectory.h5"));
  o.overwrite = true;  // --overwrite replaces instead
  run_scene(sc, o);
  EXPECT_FALSE(std::filesystem::exists(dir / "previous.3"));
  std::filesystem::remove_all(dir);
}
