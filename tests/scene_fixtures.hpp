#pragma once
// Small scenes for tests, written as scene-file text so the tests also
// exercise the parser, plus the run loop without file outputs.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "system/host_system.hpp"
#include "run/run_loop.hpp"
#include "run/simulation.hpp"
#include "paper_scene.hpp"
#include "scene/scene.hpp"

namespace cntdem::testing {

inline std::string straight_tube_toml(int elements, const std::string& effects, const std::string& extra = "") {
  return "[scene]\nname = \"test\"\neffects = [" + effects +
         "]\n"
         "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = " +
         std::to_string(elements) + "\n" + extra;
}

// Expects the scene text to be refused -- by the reader, the builder or the simulation's
// set-up, whichever sees the problem -- with a SceneError that names `key` and says `says`.
inline void expect_scene_refused(const std::string& text, const std::string& key, const std::string& says) {
  try {
    const Scene sc = parse_paper_scene(text, "scene.toml");
    const HostSystem h = build_system(sc);
    Simulation<Kokkos::DefaultHostExecutionSpace> sim(sc, h);
    ADD_FAILURE() << "accepted; expected a refusal naming " << key;
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
  }
}

// Runs every stage of the scene through the program's own run loop
// (run/run_loop.hpp: its check grid, stop criteria and health checks), with
// no outputs, and returns the number of steps taken.
template <class ExecSpace>
long run_stages(Simulation<ExecSpace>& sim) {
  RunLoop<ExecSpace> loop(sim, LoopSchedule::of(sim.scene(), false));
  loop.run();
  return sim.step_count();
}

// The scene's first stage run straight to `end` steps, and the same run split
// at `split` by a checkpoint restored into a fresh simulation: what the
// bit-for-bit restart tests compare.
template <class ExecSpace>
struct SplitRun {
  std::unique_ptr<Simulation<ExecSpace>> straight, resumed;
};
template <class ExecSpace>
SplitRun<ExecSpace> run_straight_and_split(const Scene& sc, const HostSystem& h, long split, long end) {
  SplitRun<ExecSpace> r;
  r.straight = std::make_unique<Simulation<ExecSpace>>(sc, h);
  Simulation<ExecSpace> first(sc, h);
  r.straight->begin_stage(sc.stages[0]);
  first.begin_stage(sc.stages[0]);
  for (long k = 0; k < end; ++k) r.straight->step();
  for (long k = 0; k < split; ++k) first.step();
  const io::CheckpointData c = first.checkpoint();
  r.resumed = std::make_unique<Simulation<ExecSpace>>(sc, h);
  r.resumed->restore(c, "memory");
  for (long k = split; k < end; ++k) r.resumed->step();
  return r;
}

}  // namespace cntdem::testing
