// Backend selection and the optional picture step after a run.
#include <Kokkos_Core.hpp>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "row_policy.hpp"
#include "run/backends.hpp"
#include "run/subprocess.hpp"

#ifndef CNTDEM_TOOLS_DIR
#define CNTDEM_TOOLS_DIR "tools"
#endif

namespace cntdem {

std::vector<std::string> available_backends() {
  std::vector<std::string> b;
#if defined(KOKKOS_ENABLE_CUDA)
  b.push_back("cuda");
#endif
#if defined(KOKKOS_ENABLE_OPENMP)
  b.push_back("openmp");
#endif
#if defined(KOKKOS_ENABLE_SERIAL)
  b.push_back("serial");
#endif
  return b;
}

std::string resolve_backend(const std::string& requested) {
  row_lanes_from_environment();  // a bad tuning variable is refused before anything runs
  const auto all = available_backends();
  if (requested == "default" || requested.empty()) {
    // a CPU run by default; the GPU is chosen explicitly
    for (const auto& b : all)
      if (b != "cuda") return b;
    return all.front();
  }
  std::string list;
  for (const auto& b : all) {
    if (b == requested) return b;
    list += (list.empty() ? "" : ", ") + b;
  }
  throw std::invalid_argument("--backend " + requested + ": not compiled into this binary (available: " + list + ")");
}

// The pictures are a convenience: a missing script or interpreter, or a script
// that fails, is a warning; the simulation outputs are complete either way.
void make_pictures(const std::string& dir, bool quiet) {
  const std::string script = std::string(CNTDEM_TOOLS_DIR) + "/plot_run.py";
  if (!std::filesystem::exists(script)) {
    std::cerr << "warning: " << script << " not found; no pictures written\n";
    return;
  }
  const std::string py = find_python();
  if (py.empty()) {
    std::cerr << "warning: no python3 found (/usr/bin/python3 or in PATH); no pictures written\n";
    return;
  }
  std::string why;
  if (run_program({py, script, path_argument(dir)}, quiet, &why) != 0)
    std::cerr << "warning: picture step failed (" << script << ": " << why
              << "); the simulation outputs are complete\n";
}

nlohmann::json run_scene(const Scene& scene, const RunOptions& opts) {
  const std::string b = resolve_backend(opts.backend);
  nlohmann::json rec;
#if defined(KOKKOS_ENABLE_SERIAL)
  if (b == "serial") rec = run_serial(scene, opts);
#endif
#if defined(KOKKOS_ENABLE_OPENMP)
  if (b == "openmp") rec = run_openmp(scene, opts);
#endif
#if defined(KOKKOS_ENABLE_CUDA)
  if (b == "cuda") rec = run_cuda(scene, opts);
#endif
  return rec;
}

}  // namespace cntdem
