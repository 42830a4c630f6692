#pragma once
// The one place that bridges Kokkos 3.4 (Debian's trilinos) and Kokkos 4.x:
// the device math functions moved from Kokkos::Experimental to Kokkos.
#include <Kokkos_Core.hpp>

#include <cstdint>

// Forces a helper lambda inline in host code (GCC, Clang). A pair loop's helper that the
// compiler keeps out of line holds the accumulators it captures by reference in memory, not in
// registers (measured: the nearest rule's run closer, 17% of a film step). Empty for nvcc.
#if defined(__GNUC__) && !defined(__CUDACC__)
#define CNTDEM_INLINE_LAMBDA __attribute__((always_inline))
#else
#define CNTDEM_INLINE_LAMBDA
#endif

namespace cntdem::math {
#if KOKKOS_VERSION >= 40000
using Kokkos::atan2;
using Kokkos::cos;
using Kokkos::exp;
using Kokkos::fabs;
using Kokkos::floor;
using Kokkos::pow;
using Kokkos::sin;
using Kokkos::sqrt;
#else
using Kokkos::Experimental::atan2;
using Kokkos::Experimental::cos;
using Kokkos::Experimental::exp;
using Kokkos::Experimental::fabs;
using Kokkos::Experimental::floor;
using Kokkos::Experimental::pow;
using Kokkos::Experimental::sin;
using Kokkos::Experimental::sqrt;
#endif
}  // namespace cntdem::math

namespace cntdem {
// The index of the lowest set bit of a non-zero word.
KOKKOS_INLINE_FUNCTION int lowest_set_bit(const std::uint64_t w) {
#if defined(__CUDA_ARCH__)
  return __ffsll(static_cast<long long>(w)) - 1;
#elif defined(__GNUC__)
  return __builtin_ctzll(w);
#else
  int b = 0;
  while (!((w >> b) & 1u)) ++b;
  return b;
#endif
}

// Memory that both the host and ExecSpace's kernels reach directly, for a flag a kernel raises
// and the host reads every step: on a GPU pinned host memory, so that the read costs a fence and
// no copy (a device-to-host copy of one int is a second round trip); on the host its own memory.
template <class ExecSpace>
struct HostVisibleSpace {
  using type = typename ExecSpace::memory_space;
};
#ifdef KOKKOS_ENABLE_CUDA
template <>
struct HostVisibleSpace<Kokkos::Cuda> {
  using type = Kokkos::CudaHostPinnedSpace;
};
#endif
}  // namespace cntdem
