// LAMMPS "dump custom" text trajectory, for OVITO and LAMMPS itself:
//   ITEM: ATOMS id type mol x y z vx vy vz quatw quati quatj quatk radius
// with id = StaticData id + 1 (LAMMPS refuses id 0; the H5MD ids stay 0..n-1),
// type = mol = tube + 1 and radius = element radius R. OVITO maps
// quatw/quati/quatj/quatk to Orientation.W/X/Y/Z (it stores x,y,z,w), so the
// scalar-first quaternion is rendered correctly.
// The box of each frame: along periodic axes the periodic box, flagged "pp";
// along open axes the bounding box of that frame's elements (every centre
// -/+ its radius R), flagged "ss" (shrink-wrapped, as LAMMPS writes such a
// box), so every element lies inside it. Bounds are written with 17
// significant digits (exact), atom values with 10. LAMMPS reads a frame with
//   read_dump trajectory.dump STEP x y z vx vy vz box yes add keep
// (read_dump reads only x/y/z, velocities, q, images and forces; the other
// columns are for OVITO).
#pragma once

#include "io/frame.hpp"

#include <array>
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

  // The box written for a frame with these positions (n*3): the periodic box
  // along periodic axes, the bounding box of centre -/+ radius along open
  // ones (non-finite positions are skipped; the StaticData box where no
  // finite position is left). O(n).
  void frame_box(const double* position, std::array<double, 3>& lo, std::array<double, 3>& hi) const;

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

}  // namespace cntdem::io
