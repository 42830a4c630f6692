// Builds straight tubes with Eigen: element centres along the axis at the
// bond spacing T, orientations taking the body x axis onto the tube axis.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "system/host_system.hpp"

namespace cntdem {

TubeParams tube_params_for(const TubeSpec& t) {
  if (!t.preset.empty()) return tube_preset(t.preset, t.cells_per_element);
  return tube_from_walls(t.walls, t.cells_per_element, ModuliSource::ShellTheory);
}

HostSystem build_system(const Scene& scene) {
  if (scene.generator.type != GeneratorType::None) return generate_system(scene);
  HostSystem s;
  s.box = scene.box;
  long total = 0;
  for (const auto& t : scene.tubes) total += t.elements;
  if (total > 200000000L) throw std::invalid_argument("scene has more than 2e8 elements");
  s.n = static_cast<int>(total);
  s.x.resize(3 * s.n);
  s.v.assign(3 * s.n, 0.0);
  s.omega.assign(3 * s.n, 0.0);
  s.q.resize(4 * s.n);
  s.mass.resize(s.n);
  s.inertia.resize(s.n);
  s.radius.resize(s.n);
  s.tube_radius.resize(s.n);
  s.tube.resize(s.n);
  s.index.resize(s.n);

  int id = 0;
  for (std::size_t k = 0; k < scene.tubes.size(); ++k) {
    const TubeSpec& spec = scene.tubes[k];
    // one parameter set per distinct spec
    TubeParams p = tube_params_for(spec);
    int type = -1;
    for (std::size_t tt = 0; tt < s.types.size(); ++tt)
      if (s.types[tt].name == p.name && s.types[tt].cells_per_element == p.cells_per_element)
        type = static_cast<int>(tt);
    if (type < 0) {
      type = static_cast<int>(s.types.size());
      s.types.push_back(p);
    }
    const Eigen::Vector3d dir(spec.direction[0], spec.direction[1], spec.direction[2]);
    const Eigen::Quaterniond frame = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), dir.normalized());
    const Eigen::Vector3d c(spec.center[0], spec.center[1], spec.center[2]);

    TubeLayout lay;
    lay.name = spec.name;
    lay.first = id;
    lay.count = spec.elements;
    lay.type = type;
    lay.center = spec.center;
    lay.direction = spec.direction;
    lay.frame = {frame.w(), frame.x(), frame.y(), frame.z()};
    s.tubes.push_back(lay);

    // A tube closed through the box fills its periodic edge exactly: N elements at the bond
    // spacing T must make the edge length, so that every bond, the one across the edge too, starts
    // at its rest length (a mismatch would be a hidden prestrain).
    double spacing = p.spacing;
    if (spec.periodic) {
      int axis = 0;
      for (int a = 0; a < 3; ++a)
        if (std::fabs(spec.direction[a]) > 0.5) axis = a;
      const double edge = s.box.hi[axis] - s.box.lo[axis], span = spec.elements * p.spacing;
      if (!(std::fabs(edge - span) <= 1e-6 * span)) {
        const int fits = std::max(2, static_cast<int>(std::lround(edge / p.spacing)));
        char msg[512];
        std::snprintf(msg, sizeof msg,
                      "a tube closed through the box must fill its edge: %d elements at the bond spacing %.10g A "
                      "make %.10g A, the box's %c edge is %.10g A (set the edge to %.10g A, or use %d elements: "
                      "%.10g A)",
                      spec.elements, p.spacing, span, "xyz"[axis], edge, span, fits, fits * p.spacing);
        throw SceneError(scene.source, "tube[" + std::to_string(k) + "].elements", msg);
      }
      spacing = edge / spec.elements;
    }
    for (int e = 0; e < spec.elements; ++e, ++id) {
      const Eigen::Vector3d pos = c + dir * ((e - 0.5 * (spec.elements - 1)) * spacing);
      for (int d = 0; d < 3; ++d) s.x[3 * id + d] = pos[d];
      s.q[4 * id + 0] = frame.w();
      s.q[4 * id + 1] = frame.x();
      s.q[4 * id + 2] = frame.y();
      s.q[4 * id + 3] = frame.z();
      s.mass[id] = p.mass;
      s.inertia[id] = p.inertia;
      s.radius[id] = p.radius;
      s.tube_radius[id] = p.tube_radius;
      s.tube[id] = static_cast<int>(k);
      s.index[id] = e;
      if (e > 0) {
        s.bonds.push_back({id - 1, id});
        s.bond_tube.push_back(static_cast<int>(k));
      }
    }
    if (spec.periodic) {  // the bond across the edge, last to first (bonds use the minimum image)
      s.bonds.push_back({id - 1, lay.first});
      s.bond_tube.push_back(static_cast<int>(k));
    }
  }
  return s;
}

}  // namespace cntdem
