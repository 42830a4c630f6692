// H5MD 1.1 trajectory writer (https://www.nongnu.org/h5md/).
//
// Layout written:
//   /h5md                       version=[1,1]; author/name; creator/{name,version};
//                               modules/units (version=[1,0]) since values carry 'unit'
//   /particles/tubes/box        dimension=3, boundary=["periodic"|"none" per axis],
//                               edges (hi-lo) and offset (lo), fixed datasets
//   /particles/tubes/{position,velocity,orientation,angular_velocity,force,axis}
//                               time-dependent: step, time, value[frame,n,3|4]
//   /particles/tubes/{id,species,radius,tube_radius}   fixed datasets [n]
//   /connectivity/bonds         int64 [nb,2], attribute particles_group
//   /observables/<name>/{step,time,value}              scalar time series
//   /parameters/scene           scene text; attributes scene_name, git_hash
//
// The file is flushed after every frame and every observables call, so a run
// killed midway leaves a file that readers open with all frames so far.
// HDF5 file locking is turned off for the writer so that h5py can read the
// file while the run is going on. All failures throw std::runtime_error (I/O,
// naming the path and HDF5's reason) or std::invalid_argument (bad input).
#pragma once

#include "io/frame.hpp"

#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace cntdem::io {

class H5mdWriter {
 public:
  // Creates (truncates) the file at `path` and writes all static data.
  H5mdWriter(const std::string& path, const StaticData& data);
  ~H5mdWriter();  // closes; errors are reported on stderr, never thrown
  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;

  // Appends one frame; every array pointer in `frame` must be set.
  void write_frame(const Frame& frame);

  // Appends one sample to each series /observables/<name>; a series is
  // created on first use with units[i] as its 'unit' attribute ("" = none).
  // `units` is either empty or as long as `values`.
  void write_observables(long step, double time, const std::vector<std::pair<std::string, double>>& values,
                         const std::vector<std::string>& units);

  std::size_t frames() const;
  const std::string& path() const;

  // Flushes and closes the file; later writes throw std::logic_error.
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cntdem::io
