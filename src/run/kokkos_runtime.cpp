#include "run/kokkos_runtime.hpp"

#include <Kokkos_Core.hpp>
#include <stdexcept>
#include <string>

#include "run/device_info.hpp"

namespace cntdem {
void initialize_kokkos(int threads) {
#if defined(KOKKOS_ENABLE_CUDA)
  // Kokkos starts every backend it carries, so a CUDA build needs a GPU even
  // for a CPU run; say so plainly instead of Kokkos' own failure.
  std::string why;
  if (cuda_device_count(&why) == 0)
    throw std::runtime_error(
        "this cntdem was built with CUDA, whose Kokkos initialises every backend it carries, but " + why +
        "; on a machine without a GPU use the CPU build (build/cntdem)");
#endif
#if KOKKOS_VERSION >= 40000
  Kokkos::InitializationSettings s;
  if (threads > 0) s.set_num_threads(threads);
  Kokkos::initialize(s);
#else
  Kokkos::InitArguments a;
  if (threads > 0) a.num_threads = threads;
  Kokkos::initialize(a);
#endif
}
void finalize_kokkos() { Kokkos::finalize(); }
}  // namespace cntdem
