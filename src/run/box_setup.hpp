#pragma once
// The box a run uses: the host system's box (from [box] or a generator) as
// the kernels' PeriodicBox, refused when a periodic edge is too short for a
// pair to have a single minimum image.
#include <algorithm>
#include <string>

#include "system/host_system.hpp"
#include "periodic_box.hpp"
#include "scene/scene.hpp"

namespace cntdem {

inline PeriodicBox simulation_box(const Scene& sc, const HostSystem& h) {
  PeriodicBox b;
  if (!h.box.given) return b;
  const bool generated = sc.generator.type != GeneratorType::None;
  const std::string key = generated ? "generator.elements" : "box";
  double bond_length = 0, list_radius = 0;
  for (const auto& p : h.types) {
    bond_length = std::max(bond_length, p.spacing);
    list_radius = std::max(list_radius, p.cutoff + sc.vdw.skin);
  }
  static const char* axis = "xyz";
  for (int c = 0; c < 3; ++c) {
    b.lo[c] = h.box.lo[c];
    b.length[c] = h.box.hi[c] - h.box.lo[c];
    b.periodic[c] = h.box.periodic[c] ? 1 : 0;
    if (!b.periodic[c]) continue;
    const std::string edge =
        std::string("the periodic box edge along ") + axis[c] + " is " + std::to_string(b.length[c]) + " A";
    if (sc.has("vdw") && !(b.length[c] > 2.0 * list_radius))
      throw SceneError(sc.source, key,
                       edge + "; it must exceed 2 (vdW cutoff + skin) = " + std::to_string(2.0 * list_radius) +
                           " A so that each pair has one minimum image (" +
                           (generated ? "raise generator.elements" : "enlarge the box or lower vdw.skin") + ")");
    // a bond may stretch to twice its length and still take the right image
    if (!(b.length[c] > 4.0 * bond_length))
      throw SceneError(sc.source, key,
                       edge + "; it must exceed 4 bond lengths = " + std::to_string(4.0 * bond_length) + " A");
  }
  return b;
}

}  // namespace cntdem
