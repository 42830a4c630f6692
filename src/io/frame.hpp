// Host-side data handed from the simulation to the output writers.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace cntdem::io {

// Data that does not change during a run; written once.
struct StaticData {
  std::size_t n = 0;                         // number of elements
  std::vector<long> id;                      // element ids 0..n-1
  std::vector<int> tube;                     // tube index of each element (H5MD 'species')
  std::vector<double> radius;                // element radius R (vdW cutoff radius), Angstrom
  std::vector<double> tube_radius;           // physical tube radius r, Angstrom
  std::vector<std::array<long, 2>> bonds;    // element id pairs
  bool bonds_change = false;                 // bonds may break (fracture): the connectivity is written per frame
  std::array<double, 3> box_lo{}, box_hi{};  // the box (or the bounding box when none is set), Angstrom
  std::array<bool, 3> periodic{};            // periodic directions of the box
  std::string scene_text;                    // resolved scene file text (TOML)
  std::string scene_name, program_version, git_hash;
};

// One trajectory frame; host arrays, row-major, not owned.
struct Frame {
  long step = 0;
  double time = 0;                           // ps
  const double* position = nullptr;          // n*3, Angstrom
  const double* velocity = nullptr;          // n*3, Angstrom/ps
  const double* orientation = nullptr;       // n*4, quaternion (w,x,y,z)
  const double* angular_velocity = nullptr;  // n*3, rad/ps
  const double* force = nullptr;             // n*3, eV/Angstrom
  const int* bond_intact = nullptr;          // n_bonds flags (1 intact, 0 broken), when bonds_change
  const double* box_length = nullptr;        // 3 edges of the box now (deform_box changes them); null: the static box
};

}  // namespace cntdem::io
