// GoogleTest main for Kokkos tests: starts Kokkos with 2 host threads so the
// OpenMP variants really run threaded on a 2-core machine.
#include <gtest/gtest.h>

#include "run/kokkos_runtime.hpp"

#include <cstdlib>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  // unit tests need no thread binding, and Kokkos would otherwise print a
  // warning that ctest's test discovery mistakes for test names
  setenv("OMP_PROC_BIND", "false", 0);
  // threads that sleep at barriers instead of spinning: on a shared, busy
  // machine spinning threads steal the cores their partners wait for, and
  // the many-step tests then take several times longer
  setenv("OMP_WAIT_POLICY", "passive", 0);
  cntdem::initialize_kokkos(2);
  const int rc = RUN_ALL_TESTS();
  cntdem::finalize_kokkos();
  return rc;
}
