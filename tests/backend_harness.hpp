#pragma once
// Per-backend test harness (after Cabana's): a typed test suite runs once for
// every execution space compiled in; the test name carries the backend.
#include <gtest/gtest.h>

#include <Kokkos_Core.hpp>

namespace cntdem::testing {

using Backends = ::testing::Types<
#if defined(KOKKOS_ENABLE_SERIAL)
    Kokkos::Serial
#endif
#if defined(KOKKOS_ENABLE_SERIAL) && (defined(KOKKOS_ENABLE_OPENMP) || defined(KOKKOS_ENABLE_CUDA))
    ,
#endif
#if defined(KOKKOS_ENABLE_OPENMP)
    Kokkos::OpenMP
#endif
#if defined(KOKKOS_ENABLE_OPENMP) && defined(KOKKOS_ENABLE_CUDA)
    ,
#endif
#if defined(KOKKOS_ENABLE_CUDA)
    Kokkos::Cuda
#endif
    >;

struct BackendNames {
  template <class T>
  static std::string GetName(int) {
    return T::name();
  }
};

}  // namespace cntdem::testing

#define CNTDEM_BACKEND_TEST_SUITE(Suite)   \
  template <class ExecSpace>               \
  class Suite : public ::testing::Test {}; \
  TYPED_TEST_SUITE(Suite, cntdem::testing::Backends, cntdem::testing::BackendNames)
