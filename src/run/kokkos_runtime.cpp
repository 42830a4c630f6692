#include "run/kokkos_runtime.hpp"

#include <Kokkos_Core.hpp>

namespace cntdem {
void initialize_kokkos(int threads) {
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
