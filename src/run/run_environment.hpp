#pragma once
// Facts about the build and the machine for run records.
#include <string>

namespace cntdem {
std::string git_hash();
std::string program_version();
std::string cpu_model();
std::string now_iso8601();
}  // namespace cntdem
