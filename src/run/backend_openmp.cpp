// The one place Simulation<Kokkos::OpenMP> is compiled (see simulation.hpp).
#define CNTDEM_SIMULATION_INSTANTIATION
#include "run/backends.hpp"
#include "run/runner_impl.hpp"

namespace cntdem {
template class Simulation<Kokkos::OpenMP>;

nlohmann::json run_openmp(const Scene& scene, const RunOptions& opts) {
  return run_on<Kokkos::OpenMP>(scene, opts, "openmp");
}
}  // namespace cntdem
