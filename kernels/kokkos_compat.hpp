#pragma once
// The one place that bridges Kokkos 3.4 (Debian's trilinos) and Kokkos 4.x:
// the device math functions moved from Kokkos::Experimental to Kokkos.
#include <Kokkos_Core.hpp>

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
