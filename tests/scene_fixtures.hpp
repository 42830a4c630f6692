#pragma once
// Small scenes for tests, written as scene-file text so the tests also
// exercise the parser, plus the run loop without file outputs.
#include <cmath>
#include <string>

#include "system/host_system.hpp"
#include "run/run_loop.hpp"
#include "run/simulation.hpp"
#include "scene/scene.hpp"

namespace cntdem::testing {

inline std::string straight_tube_toml(int elements, const std::string& effects, const std::string& extra = "") {
  return "[scene]\nname = \"test\"\neffects = [" + effects +
         "]\n"
         "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = " +
         std::to_string(elements) + "\n" + extra;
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

}  // namespace cntdem::testing
