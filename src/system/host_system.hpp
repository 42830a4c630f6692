#pragma once
// The system as built on the host (geometry, bonds, per-tube parameters),
// before it is copied into the execution space's Views.
#include <array>
#include <string>
#include <vector>

#include "params/tube_params.hpp"
#include "scene/scene.hpp"

namespace cntdem {

struct TubeLayout {
  std::string name;
  int first = 0, count = 0;  // element id range
  int type = 0;              // index into HostSystem::types
  Vector3 center{}, direction{};
  std::array<double, 4> frame{1, 0, 0, 0};  // quaternion (w,x,y,z) taking body x to the tube axis
};

// What a generator made, for the run record.
struct GeneratorReport {
  std::string type;
  long requested = 0, elements = 0, tubes = 0;
  int tube_elements = 0;
  unsigned long long seed = 0;
  double seconds = 0;  // generation wall time
  std::string notes;   // e.g. "4 layers of 25 tubes, coverage 0.300"
};

struct HostSystem {
  int n = 0;
  std::vector<double> x, v, omega;  // n*3
  std::vector<double> q;            // n*4 (w,x,y,z)
  std::vector<double> mass, inertia, radius, tube_radius;
  std::vector<int> tube, index;
  std::vector<std::array<int, 2>> bonds;
  std::vector<int> bond_tube;
  std::vector<TubeParams> types;
  std::vector<TubeLayout> tubes;
  BoxSpec box;                // [box] or the generator's; given = false: none
  GeneratorReport generated;  // type empty: not generated
};

// Straight tubes as the scene describes them (or its generator makes them),
// bonded along each chain.
HostSystem build_system(const Scene& scene);
// The generator's tubes (src/system/generators.cpp); scene.generator.type set.
HostSystem generate_system(const Scene& scene);
// The parameters of a tube spec (preset or walls).
TubeParams tube_params_for(const TubeSpec& t);

}  // namespace cntdem
