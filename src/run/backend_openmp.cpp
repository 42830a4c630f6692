#include "run/backends.hpp"
#include "run/runner_impl.hpp"

namespace cntdem {
nlohmann::json run_openmp(const Scene& scene, const RunOptions& opts) {
  return run_on<Kokkos::OpenMP>(scene, opts, "openmp");
}
}  // namespace cntdem
