#pragma once
// Facts about the build and the machine for run records.
#include <string>

namespace cntdem {
std::string git_hash();
std::string program_version();
// "native" where the host code was tuned for the building machine's CPU (CMake CNTDEM_NATIVE), else "portable".
std::string cpu_tuning();
std::string cpu_model();
std::string now_iso8601();
}  // namespace cntdem
