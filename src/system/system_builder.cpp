// Builds straight tubes with Eigen: element centres along the axis at the
// bond spacing T, orientations taking the body x axis onto the tube axis.
#include <Eigen/Geometry>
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

    for (int e = 0; e < spec.elements; ++e, ++id) {
      const Eigen::Vector3d pos = c + dir * ((e - 0.5 * (spec.elements - 1)) * p.spacing);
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
  }
  return s;
}

}  // namespace cntdem
