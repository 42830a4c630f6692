// GoogleTest main for Kokkos tests: starts Kokkos with 2 host threads so the
// OpenMP variants really run threaded on a 2-core machine.
//
// A CUDA build cannot start Kokkos without a GPU (Kokkos initialises every
// backend it carries), so there every test is skipped: the binary says why
// and exits with 77, which ctest reports as "Skipped" (SKIP_RETURN_CODE in
// tests/CMakeLists.txt). Listing the tests needs no Kokkos, so ctest's test
// discovery works on a build machine without a GPU.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "run/device_info.hpp"
#include "run/kokkos_runtime.hpp"
#include "run/runner.hpp"

int main(int argc, char** argv) {
  bool listing = false;  // (InitGoogleTest removes the gtest flags from argv)
  for (int i = 1; i < argc; ++i) listing = listing || std::strncmp(argv[i], "--gtest_list_tests", 18) == 0;
  ::testing::InitGoogleTest(&argc, argv);
  if (listing) return RUN_ALL_TESTS();
  const auto backends = cntdem::available_backends();
  std::string why;
  if (std::find(backends.begin(), backends.end(), "cuda") != backends.end() && cntdem::cuda_device_count(&why) == 0) {
    std::printf("[  SKIPPED ] all tests of this CUDA build: %s (they run on a GPU machine)\n", why.c_str());
    return 77;
  }
  // unit tests need no thread binding, and Kokkos would otherwise print a
  // warning that ctest's test discovery mistakes for test names
  setenv("OMP_PROC_BIND", "false", 0);
  // (OMP_WAIT_POLICY cannot be set here: libgomp reads it when it loads,
  // before main. tests/CMakeLists.txt sets it per test instead.)
  cntdem::initialize_kokkos(2);
  const int rc = RUN_ALL_TESTS();
  cntdem::finalize_kokkos();
  return rc;
}
