#pragma once
// Two splines of one grid (a law's repulsive and attractive factors, host
// src/params/vdw_eq2_table.hpp) as the device table the tabulated laws read:
// per interval the first spline's cubic (a, b, c, d), then the second's.
#include <Kokkos_Core.hpp>
#include <string>

#include "params/vdw_eq2_table.hpp"

namespace cntdem {

template <class MemSpace>
Kokkos::View<double* [8], MemSpace> upload_spline_pair(const UniformSpline& rep, const UniformSpline& att,
                                                       const char* label) {
  const int n = rep.intervals();
  Kokkos::View<double* [8], MemSpace> coef(std::string(label), n);
  auto h = Kokkos::create_mirror_view(coef);
  for (int k = 0; k < n; ++k) {
    h(k, 0) = rep.a[k], h(k, 1) = rep.b[k], h(k, 2) = rep.c[k], h(k, 3) = rep.d[k];
    h(k, 4) = att.a[k], h(k, 5) = att.b[k], h(k, 6) = att.c[k], h(k, 7) = att.d[k];
  }
  Kokkos::deep_copy(coef, h);
  return coef;
}

}  // namespace cntdem
