#include "run/run_environment.hpp"

#include <chrono>
#include <ctime>
#include <fstream>

#ifndef CNTDEM_VERSION
#define CNTDEM_VERSION "0.0.0"
#endif

namespace cntdem {
const char* build_git_hash();  // generated at build time (cmake/git_hash.cmake)
std::string git_hash() { return build_git_hash(); }
std::string program_version() { return CNTDEM_VERSION; }
#ifndef CNTDEM_NATIVE_CPU
#define CNTDEM_NATIVE_CPU 0
#endif
std::string cpu_tuning() { return CNTDEM_NATIVE_CPU ? "native" : "portable"; }
std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto p = line.find(':');
      return p == std::string::npos ? line : line.substr(p + 2);
    }
  return "unknown CPU";
}
std::string now_iso8601() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}
}  // namespace cntdem
