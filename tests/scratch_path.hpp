#pragma once
// A path in the temporary folder that no other test process uses: ctest runs
// the tests of one executable as separate processes in parallel (-j), and
// several worktrees may run their suites on one machine at once, so fixed
// names under /tmp would race. The process id keeps them apart.
#include <unistd.h>

#include <filesystem>
#include <string>

namespace cntdem::testing_support {

inline std::string scratch_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("cntdem_" + name + "_" + std::to_string(::getpid()))).string();
}

}  // namespace cntdem::testing_support
