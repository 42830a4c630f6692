// The one place Simulation<Kokkos::Serial> is compiled (see simulation.hpp).
#define CNTDEM_SIMULATION_INSTANTIATION
#include "run/backends.hpp"
#include "run/runner_impl.hpp"

namespace cntdem {
template class Simulation<Kokkos::Serial>;

nlohmann::json run_serial(const Scene& scene, const RunOptions& opts) {
  return run_on<Kokkos::Serial>(scene, opts, "serial");
}
}  // namespace cntdem
