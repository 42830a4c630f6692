#pragma once
// Small scenes for tests, written as scene-file text so the tests also
// exercise the parser, plus a protocol loop without file outputs.
#include <cmath>
#include <string>

#include "system/host_system.hpp"
#include "run/simulation.hpp"
#include "scene/scene.hpp"

namespace cntdem::testing {

inline std::string straight_tube_toml(int elements, const std::string& effects, const std::string& extra = "") {
  return "[scene]\nname = \"test\"\neffects = [" + effects + "]\n"
         "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = " + std::to_string(elements) + "\n" + extra;
}

// Runs every stage of the scene (honouring until_max_force, checked every 50
// steps) and returns the number of steps taken.
template <class ExecSpace>
long run_stages(Simulation<ExecSpace>& sim) {
  for (const auto& st : sim.scene().stages) {
    sim.begin_stage(st);
    for (long k = 0; k < st.steps; ++k) {
      sim.compute_forces();
      if (st.until_max_force > 0 && k >= st.min_steps && k % 50 == 0) {
        if (sim.thermo().residual() < st.until_max_force) break;
      }
      sim.advance();
    }
  }
  sim.compute_forces();
  return sim.step_count();
}

}  // namespace cntdem::testing
