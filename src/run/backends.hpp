#pragma once
// The execution spaces compiled into this binary. Each backend's run loop is
// instantiated in its own translation unit (backend_<name>.cpp) from the same
// templated source.
#include <nlohmann/json.hpp>

#include "run/runner.hpp"

namespace cntdem {
nlohmann::json run_serial(const Scene& scene, const RunOptions& opts);
nlohmann::json run_openmp(const Scene& scene, const RunOptions& opts);
nlohmann::json run_cuda(const Scene& scene, const RunOptions& opts);
}  // namespace cntdem
