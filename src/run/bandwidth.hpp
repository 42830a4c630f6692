#pragma once
// The memory bandwidth a backend achieves on a plain streaming copy: the
// ceiling that kernel byte counts are compared with ("achieved bandwidth as a
// fraction of the measured copy bandwidth of the same card").
#include <nlohmann/json.hpp>
#include <string>

namespace cntdem {

// Copies a View of `mib` MiB into another of the backend's memory space,
// `reps` times after a warm-up, two ways: Kokkos::deep_copy (cudaMemcpy on a
// GPU) and a Kokkos kernel b(i) = a(i). Bandwidth counts bytes read plus bytes
// written (2 x size) over the median time; the copies are checked element by
// element. Kokkos must be initialised.
nlohmann::json measure_copy_bandwidth(const std::string& backend, double mib, int reps);

}  // namespace cntdem
