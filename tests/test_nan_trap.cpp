// Stability case 9, the NaN trap: a NaN injected into one element right after
// one effect is reported within one check interval with the element, the step
// it appeared at and the effect that produced it; the last good state is kept
// as a checkpoint that restarts cleanly, and the outputs so far stay readable
// (H5MD, thermo log, run.json with status failed and the details).
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "run_fixtures.hpp"
#include "io/checkpoint_file.hpp"
#include "run/runner.hpp"
#include "scene_fixtures.hpp"
#include "scratch_path.hpp"

using namespace cntdem;
namespace fs = std::filesystem;

namespace {

// Two tubes in vdW contact, a load on one end: every effect runs each step.
const std::string kScene =
    "[scene]\nname = \"nan-trap\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n"
    "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 10\n"
    "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 10\ncenter = [\"0 A\", \"24 A\", \"0 A\"]\n"
    "[[group]]\nname = \"tip\"\ntube = \"b\"\nelements = [-1, -1]\n"
    "[[stage]]\nsteps = 400\n"
    "  [[stage.action]]\n  type = \"force\"\n  group = \"tip\"\n  value = [\"0 eV/A\", \"0.1 eV/A\", \"0 eV/A\"]\n"
    "[output]\nframe_every = 20\nthermo_every = 50\nlammps_dump = false\n";

constexpr long kCheckEvery = 50;  // = thermo_every (the runner checks at least every 100 steps)

long frames_in(const std::string& h5) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return -1;
  const hid_t d = H5Dopen2(f, "/particles/tubes/position/value", H5P_DEFAULT);
  const hid_t sp = H5Dget_space(d);
  hsize_t dims[3] = {0, 0, 0};
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  return static_cast<long>(dims[0]);
}

}  // namespace

// Through the runner, for each effect the pipeline has.
TEST(NanTrap, InjectedNaNIsTracedToElementStepAndEffect) {
  const Scene sc = parse_paper_scene(kScene, "nan.toml");
  const long inject_step = 137;
  for (const std::string effect : {"bonds", "vdw", "actions", "integration"}) {
    const std::string dir = testing_support::scratch_path("nan_" + effect);
    fs::remove_all(dir);
    RunOptions o = cntdem::testing::quiet_run(dir);
    o.fault = {inject_step, 13, effect};
    try {
      run_scene(sc, o);
      ADD_FAILURE() << effect << ": the NaN went unnoticed";
    } catch (const std::runtime_error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("produced by effect '" + effect + "'"), std::string::npos) << msg;
      EXPECT_NE(msg.find("element 13"), std::string::npos) << msg;
      EXPECT_NE(msg.find("at step " + std::to_string(inject_step)), std::string::npos) << msg;
      EXPECT_NE(msg.find("checkpoint.h5"), std::string::npos) << msg;
    }
    const auto rec = nlohmann::json::parse(std::ifstream(dir + "/run.json"));
    const std::string status = rec["status"];
    EXPECT_EQ(status.rfind("failed: non-finite state at step", 0), 0u) << status;
    const auto& origin = rec["failure"]["origin"];
    EXPECT_EQ(origin["effect"], effect);
    EXPECT_EQ(origin["element"], 13);
    EXPECT_EQ(origin["tube"], 1);
    EXPECT_EQ(origin["index"], 3);
    EXPECT_EQ(origin["step"], inject_step);
    EXPECT_EQ(rec["failed_element"], 13);
    // reported within one check interval
    const long detected = rec["failure"]["detected_at_step"];
    EXPECT_GT(detected, inject_step - 1);
    EXPECT_LE(detected - inject_step, kCheckEvery) << effect;
    // the last good state: the check before the NaN, readable and restartable
    const long good = rec["failure"]["checkpoint_step"];
    EXPECT_LE(good, inject_step);
    EXPECT_GT(good, inject_step - kCheckEvery - 1);
    const io::CheckpointData ck = io::read_checkpoint(dir + "/checkpoint.h5");
    EXPECT_EQ(ck.step, good);
    for (const auto& a : ck.arrays)
      for (double v : a.real) ASSERT_TRUE(std::isfinite(v)) << a.name;
    // outputs so far
    EXPECT_GE(frames_in(dir + "/trajectory.h5"), detected / 20);
    std::ifstream log(dir + "/thermo.log");
    int lines = 0;
    for (std::string l; std::getline(log, l);) ++lines;
    EXPECT_GE(lines, 1 + static_cast<int>(good / 50));
    // the kept state continues: restarted without the fault, the run completes
    const std::string cont = dir + "_restart";
    fs::remove_all(cont);
    RunOptions r = cntdem::testing::quiet_run(cont);
    r.restart = dir + "/checkpoint.h5";
    const auto rr = run_scene(sc, r);
    EXPECT_EQ(rr["status"], "completed");
    EXPECT_EQ(rr["steps"], 400);
    fs::remove_all(dir);
    fs::remove_all(cont);
  }
}

// [output] check_every sets the trap's interval: 7 steps here, so the NaN put
// in at step 137 is reported at step 140 (the first multiple of 7 after it).
TEST(NanTrap, CheckIntervalIsASceneSetting) {
  std::string text = kScene;
  text.replace(text.find("thermo_every = 50"), 17, "thermo_every = 50\ncheck_every = 7");
  const Scene sc = parse_paper_scene(text, "nan7.toml");
  ASSERT_EQ(sc.output.check_every, 7);
  const std::string dir = testing_support::scratch_path("nan_check7");
  fs::remove_all(dir);
  RunOptions o = cntdem::testing::quiet_run(dir);
  o.fault = {137, 5, "bonds"};
  EXPECT_THROW(run_scene(sc, o), NonFiniteError);
  const auto rec = nlohmann::json::parse(std::ifstream(dir + "/run.json"));
  EXPECT_EQ(rec["failure"]["detected_at_step"], 140);
  EXPECT_EQ(rec["failure"]["checkpoint_step"], 133);  // the last check before the NaN
  EXPECT_EQ(rec["failure"]["origin"]["step"], 137);
  EXPECT_EQ(rec["failure"]["origin"]["element"], 5);
  EXPECT_EQ(rec["failure"]["origin"]["effect"], "bonds");
  fs::remove_all(dir);
}

CNTDEM_BACKEND_TEST_SUITE(NanTrapTrace);

// The replay itself, on every backend: restored to the last good state, it
// finds the element, the step and the effect.
TYPED_TEST(NanTrapTrace, ReplayFindsTheOrigin) {
  const Scene sc = parse_paper_scene(kScene, "nan.toml");
  const HostSystem h = build_system(sc);
  Simulation<TypeParam> sim(sc, h);
  sim.inject_fault({71, 4, "vdw"});
  sim.begin_stage(sc.stages[0]);
  long detected = -1;
  for (long k = 0; k < 200 && detected < 0; ++k) {
    const bool check = k % 25 == 0;
    if (check) sim.take_snapshot();
    sim.compute_forces();
    if (check) {
      try {
        sim.check_health();
        sim.snapshot_passed();
      } catch (const NonFiniteError& e) {
        // the guard in the position update saw the NaN velocity at once
        EXPECT_EQ(e.step(), 71);
        EXPECT_EQ(e.element(), 4);
        detected = sim.step_count();
        break;
      }
    }
    sim.advance();
  }
  ASSERT_EQ(detected, 75);
  EXPECT_EQ(sim.good_step(), 50);
  const auto o = sim.trace_non_finite(detected);
  ASSERT_TRUE(o.found);
  EXPECT_EQ(o.step, 71);
  EXPECT_EQ(o.element, 4);
  EXPECT_EQ(o.effect, "vdw");
  EXPECT_EQ(o.replayed_from, 50);
}

// A real instability (dt at 1.2x the critical step, no injection): the trace
// names the effect where the first non-finite number appeared.
TEST(NanTrap, RealBlowUpIsTraced) {
  const std::string text =
      "[scene]\nname = \"unstable\"\neffects = [\"bonds\"]\n"
      "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 20\n"
      "[[group]]\nname = \"tip\"\ntube = \"t\"\nelements = [-1, -1]\n"
      "[time]\ndt = \"22 fs\"\nallow_above_critical = true\n"
      "[[stage]]\nsteps = 100000\n"
      "  [[stage.action]]\n  type = \"force\"\n  group = \"tip\"\n  value = [\"1 eV/A\", \"0.5 eV/A\", \"0 eV/A\"]\n"
      "[output]\nthermo_every = 20\nh5md = false\nlammps_dump = false\n";
  const Scene sc = parse_paper_scene(text, "unstable.toml");
  const std::string dir = testing_support::scratch_path("nan_real");
  fs::remove_all(dir);
  EXPECT_THROW(run_scene(sc, cntdem::testing::quiet_run(dir)), std::runtime_error);
  const auto rec = nlohmann::json::parse(std::ifstream(dir + "/run.json"));
  const auto& origin = rec["failure"]["origin"];
  ASSERT_TRUE(origin.contains("effect")) << rec["failure"].dump();
  const std::string effect = origin["effect"], what = origin["what"];
  // the stability guard (in the integrator) stops it before anything overflows
  EXPECT_TRUE(effect == "integration" || effect == "bonds") << effect;
  EXPECT_TRUE(what == "stability limit exceeded" || what == "non-finite value") << what;
  EXPECT_LE(rec["failure"]["detected_at_step"].get<long>() - origin["step"].get<long>(), 20);
  EXPECT_EQ(rec["failed_element"], origin["element"]);
  std::printf("real blow-up: first %s at step %ld in element %d, effect %s (detected at %ld)\n", what.c_str(),
              origin["step"].get<long>(), origin["element"].get<int>(), effect.c_str(),
              rec["failure"]["detected_at_step"].get<long>());
  fs::remove_all(dir);
}
