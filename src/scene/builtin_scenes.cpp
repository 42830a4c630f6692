#include "builtin_ring.hpp"
#include "scene/scene.hpp"

namespace cntdem {
Scene builtin_ring_scene(const std::vector<std::string>& overrides) {
  return parse_scene(kBuiltinRingToml, "configs/ring.toml (built in)", overrides);
}
}  // namespace cntdem
