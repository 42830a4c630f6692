#include "run/backends.hpp"
#include "run/runner_impl.hpp"

namespace cntdem {
nlohmann::json run_cuda(const Scene& scene, const RunOptions& opts) {
  return run_on<Kokkos::Cuda>(scene, opts, "cuda");
}
}  // namespace cntdem
