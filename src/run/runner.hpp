#pragma once
// Runs a scene end to end on a chosen backend: protocol stages, outputs
// (H5MD + XDMF, LAMMPS dump, thermo log, JSON run record, pictures), analysis.
#include <nlohmann/json.hpp>
#include <string>

#include "run/fault_injection.hpp"
#include "scene/scene.hpp"

namespace cntdem {

struct RunOptions {
  std::string out_dir = "out";
  std::string backend = "default";  // serial | openmp | cuda | default (the best compiled in)
  bool quiet = false;
  bool plots = true;            // run tools/plot_run.py after the run
  bool outputs = true;          // write files at all (tests may turn them off)
  std::string restart;          // checkpoint file to continue from; "" = start from the scene
  long checkpoint_every = -1;   // steps between checkpoints; < 0 = the scene's [output] checkpoint_every
  bool profile = false;         // per-kernel times (fences each kernel group); also [output] profile = true
  bool overwrite = false;       // replace a previous run's files in out_dir instead of keeping them in previous.N/
  FaultInjection fault;         // test hook for the NaN trap; off by default
  long interrupt_at_step = -1;  // test hook: act as if SIGINT arrived at this step; < 0 = off
};

// Backends compiled into this binary, best first.
std::vector<std::string> available_backends();
// Throws std::invalid_argument for an unknown or not compiled-in backend.
std::string resolve_backend(const std::string& requested);

// Draws the pictures of a finished run in `dir` (tools/plot_run.py); a
// failure is a warning, never an error of the run.
void make_pictures(const std::string& dir, bool quiet);

// Runs the scene; returns the run record (also written to out_dir/run.json).
// Throws on bad input or a failed run, after writing what it had. A run
// stopped by SIGINT/SIGTERM/SIGHUP returns normally: its record's status
// says "interrupted (SIGINT) at step N" and `interrupted.signal_number` which.
nlohmann::json run_scene(const Scene& scene, const RunOptions& opts);

}  // namespace cntdem
