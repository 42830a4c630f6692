// The one place Simulation<Kokkos::Cuda> is compiled (see simulation.hpp).
#define CNTDEM_SIMULATION_INSTANTIATION
#include "run/backends.hpp"
#include "run/runner_impl.hpp"

namespace cntdem {
template class Simulation<Kokkos::Cuda>;

nlohmann::json run_cuda(const Scene& scene, const RunOptions& opts) {
  return run_on<Kokkos::Cuda>(scene, opts, "cuda");
}
}  // namespace cntdem
