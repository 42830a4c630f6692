#pragma once
// What the tests that run the whole program (run/runner.hpp) share: quiet run
// options into a folder, and reading back what the run wrote.
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "run/runner.hpp"

namespace cntdem::testing {

// Serial, no progress lines, no pictures, into `dir`.
inline RunOptions quiet_run(const std::string& dir) {
  RunOptions o;
  o.out_dir = dir;
  o.backend = "serial";
  o.quiet = true;
  o.plots = false;
  return o;
}

inline std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

inline nlohmann::json read_json(const std::string& path) { return nlohmann::json::parse(read_text(path)); }

}  // namespace cntdem::testing
