#pragma once
// Test scenes are written against the paper's model: their expected values
// (Eq. (1) equilibria, stored reference forces, nearest-rule counts, dt =
// 0.5 dt_c) are the paper's. A scene file without a [model] table gets the
// "recommended" preset, so the tests state theirs: a [model] table at the end
// of the text (valid after any table; line numbers of errors are unchanged).
// A text that has its own [model] table keeps it.
#include <string>
#include <vector>

#include "scene/scene.hpp"

namespace cntdem {
inline Scene parse_paper_scene(const std::string& text, const std::string& source,
                               const std::vector<std::string>& overrides = {}) {
  if (text.find("[model]") != std::string::npos) return parse_scene(text, source, overrides);
  return parse_scene(text + "\n[model]\npreset = \"paper\"\n", source, overrides);
}
}  // namespace cntdem
