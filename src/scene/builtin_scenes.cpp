#include "builtin_ring.hpp"
#include "scene/scene.hpp"

namespace cntdem {
Scene builtin_ring_scene() { return parse_scene(kBuiltinRingToml, "configs/ring.toml (built in)"); }
}  // namespace cntdem
