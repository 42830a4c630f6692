// A run loses nothing and writes only where it should: an interrupted run
// checkpoints the step it stopped at and continues bit for bit; a folder in
// use by another run is refused; links and special files named like outputs
// are refused, and a link planted under a temporary name is never followed;
// a ring analysis of something that is no ring says so; the stability
// guard's advice names the real cause.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/checkpoint_file.hpp"
#include "io/output_folder.hpp"
#include "run_fixtures.hpp"
#include "paper_scene.hpp"
#include "run/runner.hpp"
#include "scene/scene.hpp"
#include "scratch_path.hpp"

using namespace cntdem;
using cntdem::testing::read_text;
namespace fs = std::filesystem;

namespace {

// Two tubes in vdW contact, damped: bonds, the neighbour list and damping
// all carry state across the interruption.
const std::string kTwoTubes =
    "[scene]\nname = \"two\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n"
    "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 12\n"
    "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"0 A\", \"27 A\", \"0 A\"]\n"
    "[[stage]]\nname = \"approach\"\nsteps = 150\n[[stage]]\nname = \"settle\"\nsteps = 150\n"
    "[output]\nthermo_every = 50\ncheckpoint_every = 1000\nlammps_dump = false\n";

std::string last_line(const fs::path& p) {
  std::ifstream f(p);
  std::string line, last;
  while (std::getline(f, line))
    if (!line.empty()) last = line;
  return last;
}

}  // namespace

TEST(RunSafety, InterruptCheckpointsTheStepAndRestartContinuesBitForBit) {
  const Scene sc = parse_paper_scene(kTwoTubes, "two.toml");
  const std::string base = testing_support::scratch_path("interrupt");
  fs::remove_all(base);

  const auto whole = run_scene(sc, cntdem::testing::quiet_run(base + "/whole"));
  ASSERT_EQ(whole["status"], "completed");

  RunOptions cut = cntdem::testing::quiet_run(base + "/cut");
  cut.interrupt_at_step = 187;  // inside the second stage, off every output grid
  const auto rec = run_scene(sc, cut);
  EXPECT_EQ(rec["status"], "interrupted (SIGINT) at step 187");
  EXPECT_EQ(rec["interrupted"]["signal_number"], SIGINT);
  EXPECT_EQ(rec["stages"].back()["ended_by"], "interrupted (SIGINT)");
  EXPECT_FALSE(rec.contains("analysis"));
  const auto on_disk = nlohmann::json::parse(read_text(base + "/cut/run.json"));
  EXPECT_EQ(on_disk["status"], rec["status"]);
  // the step it stopped at: checkpointed, logged
  const io::CheckpointData ck = io::read_checkpoint(base + "/cut/checkpoint.h5");
  EXPECT_EQ(ck.step, 187);
  EXPECT_EQ(ck.stage_index, 1);
  EXPECT_EQ(last_line(base + "/cut/thermo.log").substr(0, 12), "         187");

  RunOptions more = cntdem::testing::quiet_run(base + "/more");
  more.restart = base + "/cut/checkpoint.h5";
  const auto cont = run_scene(sc, more);
  ASSERT_EQ(cont["status"], "completed");
  EXPECT_EQ(cont["steps"], whole["steps"]);
  // energies, residual forces and torques of the final state, to the last bit
  EXPECT_EQ(cont["final"], whole["final"]) << cont["final"].dump() << "\n" << whole["final"].dump();
  fs::remove_all(base);
}

// A restart into the folder it came from: the checkpoint it read moves into
// previous.1 with the rest of that run, and the record names where it is now.
TEST(RunSafety, RestartedFromNamesWhereTheCheckpointIsNow) {
  const Scene sc = parse_paper_scene(kTwoTubes, "two.toml");
  const std::string dir = testing_support::scratch_path("restart_here");
  fs::remove_all(dir);
  RunOptions cut = cntdem::testing::quiet_run(dir);
  cut.interrupt_at_step = 120;
  ASSERT_EQ(run_scene(sc, cut)["status"], "interrupted (SIGINT) at step 120");
  RunOptions again = cntdem::testing::quiet_run(dir);
  again.restart = dir + "/checkpoint.h5";
  const auto rec = run_scene(sc, again);
  EXPECT_EQ(rec["status"], "completed");
  EXPECT_EQ(rec["restarted_from"]["checkpoint"], dir + "/previous.1/checkpoint.h5");
  EXPECT_EQ(io::read_checkpoint(dir + "/previous.1/checkpoint.h5").step, 120);
  fs::remove_all(dir);
}

TEST(RunSafety, AFolderInUseIsRefused) {
  const Scene sc = parse_paper_scene(kTwoTubes, "two.toml");
  const std::string dir = testing_support::scratch_path("busy");
  fs::remove_all(dir);
  const io::OutputFolder running(dir, {"run.json"});  // as a run in progress holds it
  std::ofstream(dir + "/run.json") << "{\"status\": \"running\"}\n";
  try {
    run_scene(sc, cntdem::testing::quiet_run(dir));
    ADD_FAILURE() << "a second run was let into a busy folder";
  } catch (const io::OutputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("is in use by another cntdem run"), std::string::npos) << m;
    EXPECT_NE(m.find("pid " + std::to_string(::getpid())), std::string::npos) << m;
  }
  // the running run's files are where they were
  EXPECT_EQ(read_text(dir + "/run.json"), "{\"status\": \"running\"}\n");
  EXPECT_FALSE(fs::exists(dir + "/previous.1"));
  fs::remove_all(dir);
}

TEST(RunSafety, LinksAndSpecialFilesNamedLikeOutputsAreRefused) {
  const Scene sc = parse_paper_scene(kTwoTubes, "two.toml");
  const std::string base = testing_support::scratch_path("links");
  fs::remove_all(base);
  fs::create_directories(base + "/out");
  std::ofstream(base + "/victim") << "keep\n";
  fs::create_symlink(base + "/victim", base + "/out/thermo.log");
  try {
    run_scene(sc, cntdem::testing::quiet_run(base + "/out"));
    ADD_FAILURE() << "a planted link was accepted";
  } catch (const io::OutputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'thermo.log' there is a symbolic link to " + base + "/victim"), std::string::npos) << m;
  }
  EXPECT_EQ(read_text(base + "/victim"), "keep\n");

  // a FIFO would block the open for ever: refused at once
  fs::remove(base + "/out/thermo.log");
  ASSERT_EQ(::mkfifo((base + "/out/trajectory.h5").c_str(), 0644), 0);
  try {
    run_scene(sc, cntdem::testing::quiet_run(base + "/out"));
    ADD_FAILURE() << "a FIFO was accepted";
  } catch (const io::OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("'trajectory.h5' there is a FIFO"), std::string::npos) << e.what();
  }
  fs::remove_all(base);
}

// A link that appears under a temporary name after the folder was checked is
// replaced, not written through.
TEST(RunSafety, ALinkPlantedDuringTheRunIsNotFollowed) {
  const std::string base = testing_support::scratch_path("late_link");
  fs::remove_all(base);
  fs::create_directories(base);
  std::ofstream(base + "/victim") << "keep\n";
  const io::OutputFolder folder(base + "/out", {"run.json"});
  fs::create_symlink(base + "/victim", base + "/out/run.json.tmp");
  folder.write_atomically("run.json", "{}\n");
  EXPECT_EQ(read_text(base + "/out/run.json"), "{}\n");
  fs::create_symlink(base + "/victim", base + "/out/thermo.log");
  std::FILE* f = folder.create_stream("thermo.log");
  ASSERT_NE(f, nullptr);
  std::fputs("# log\n", f);
  std::fclose(f);
  EXPECT_FALSE(fs::is_symlink(base + "/out/thermo.log"));
  fs::create_symlink(base + "/victim", base + "/out/checkpoint.h5.tmp");
  io::remove_for_exclusive_create(base + "/out/checkpoint.h5.tmp");
  EXPECT_FALSE(fs::exists(fs::symlink_status(base + "/out/checkpoint.h5.tmp")));
  EXPECT_EQ(read_text(base + "/victim"), "keep\n");
  fs::remove_all(base);
}

TEST(RunSafety, RingAnalysisOfAStraightTubeDoesNotApply) {
  const std::string text =
      "[scene]\nname = \"straight\"\neffects = [\"bonds\"]\nanalysis = \"ring\"\n"
      "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 20\n"
      "[[stage]]\nsteps = 5\n[output]\nlammps_dump = false\n";
  const std::string dir = testing_support::scratch_path("not_a_ring");
  fs::remove_all(dir);
  const auto rec = run_scene(parse_paper_scene(text, "straight.toml"), cntdem::testing::quiet_run(dir));
  ASSERT_TRUE(rec.contains("analysis"));
  EXPECT_EQ(rec["analysis"]["applies"], false);
  EXPECT_NE(rec["analysis"]["reason"].get<std::string>().find("not a closed loop"), std::string::npos)
      << rec["analysis"];
  EXPECT_FALSE(rec["analysis"].contains("radius_nm"));
  fs::remove_all(dir);
}

// Within the critical step the guard blames the load, not dt.
TEST(RunSafety, InstabilityFromAHugeForceBlamesTheForce) {
  const std::string text =
      "[scene]\nname = \"yank\"\neffects = [\"bonds\"]\n"
      "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 10\n"
      "[[group]]\nname = \"tip\"\ntube = \"t\"\nelements = [-1, -1]\n"
      "[[stage]]\nname = \"pull\"\nsteps = 2000\n"
      "  [[stage.action]]\n  type = \"force\"\n  group = \"tip\"\n  value = [\"1e5 eV/A\", \"0 eV/A\", \"0 eV/A\"]\n"
      "[output]\nlammps_dump = false\nh5md = false\n";
  const std::string dir = testing_support::scratch_path("yank");
  fs::remove_all(dir);
  try {
    run_scene(parse_paper_scene(text, "yank.toml"), cntdem::testing::quiet_run(dir));
    ADD_FAILURE() << "a 1e5 eV/A tip force ran";
  } catch (const std::exception& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("a smaller dt is unlikely to help"), std::string::npos) << m;
    EXPECT_NE(m.find("the force on group 'tip'"), std::string::npos) << m;
    EXPECT_EQ(m.find("Use a smaller dt"), std::string::npos) << m;
  }
  fs::remove_all(dir);
}
