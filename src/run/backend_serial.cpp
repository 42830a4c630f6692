#include "run/backends.hpp"
#include "run/runner_impl.hpp"

namespace cntdem {
nlohmann::json run_serial(const Scene& scene, const RunOptions& opts) {
  return run_on<Kokkos::Serial>(scene, opts, "serial");
}
}  // namespace cntdem
