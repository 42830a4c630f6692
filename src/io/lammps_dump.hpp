// LAMMPS "dump custom" text trajectory, for OVITO:
//   ITEM: ATOMS id type mol x y z vx vy vz quatw quati quatj quatk radius
// with type = mol = tube + 1 and radius = element radius R. OVITO maps
// quatw/quati/quatj/quatk to Orientation.W/X/Y/Z (it stores x,y,z,w), so the
// scalar-first quaternion is rendered correctly.
#pragma once

#include "io/frame.hpp"

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace cntdem::io {

class LammpsDump {
public:
  // Creates (truncates) the file; throws std::runtime_error if it cannot.
  LammpsDump(const std::string& path, const StaticData& data);
  // The same on a stream already opened for writing (taken over and closed
  // here); `path` names it in errors.
  LammpsDump(std::FILE* file, const std::string& path, const StaticData& data);

  // Appends one frame and flushes; position, velocity and orientation must be set.
  void write_frame(const Frame& frame);

private:
  struct Closer {
    void operator()(std::FILE* f) const { std::fclose(f); }
  };

  std::string path_;
  std::vector<long> id_;
  std::vector<int> tube_;
  std::vector<double> radius_;
  std::array<double, 3> lo_, hi_;
  std::array<bool, 3> periodic_;
  std::unique_ptr<std::FILE, Closer> file_;
};

} // namespace cntdem::io
