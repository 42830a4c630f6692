#pragma once
// Reading back what the writers put in an HDF5 file, for tests.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <vector>

namespace cntdem::testing {

// Closes an HDF5 id of any kind at scope exit.
struct Id {
  hid_t id;
  ~Id() {
    if (id >= 0) H5Idec_ref(id);
  }
  operator hid_t() const { return id; }
};

std::vector<hsize_t> dims(hid_t file, const char* path) {
  Id d{H5Dopen2(file, path, H5P_DEFAULT)};
  Id s{H5Dget_space(d)};
  std::vector<hsize_t> out(static_cast<std::size_t>(H5Sget_simple_extent_ndims(s)));
  H5Sget_simple_extent_dims(s, out.data(), nullptr);
  return out;
}

template <class T>
std::vector<T> read(hid_t file, const char* path, hid_t mem_type) {
  Id d{H5Dopen2(file, path, H5P_DEFAULT)};
  Id s{H5Dget_space(d)};
  std::vector<T> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
  EXPECT_GE(H5Dread(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), 0) << path;
  return out;
}

}  // namespace cntdem::testing
