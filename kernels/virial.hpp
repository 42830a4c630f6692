#pragma once
// The virial W_ab = -dE/d(eps_ab): how the energy changes under a homogeneous
// (affine) strain x -> (1 + eps) x of every position, orientations fixed.
// For a pair or bond with separation d = x_j - x_i and force f on j it is
// f_a d_b; for a many-body term, the sum over its displacement vectors of
// (dE/dv)-terms the same way. Each effect writes one 3x3 row per element or
// bond (a row-major 9-vector), and the rows are summed here; the stress is
// then sigma = -(K + W) / V with K = sum m v v (tension positive, docs/model.md).
#include "kokkos_compat.hpp"
#include "vec3.hpp"

namespace cntdem {

struct Tensor3 {
  double v[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};  // row-major: v[3 a + b]
  Tensor3& operator+=(const Tensor3& o) {
    for (int k = 0; k < 9; ++k) v[k] += o.v[k];
    return *this;
  }
};

// W += f (x) d on a row of a (rows x 9) View.
template <class View>
KOKKOS_INLINE_FUNCTION void add_virial_row(const View& w, const int row, const Vec3<double>& f, const Vec3<double>& d) {
  const double fa[3] = {f.x, f.y, f.z}, db[3] = {d.x, d.y, d.z};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) w(row, 3 * a + b) += fa[a] * db[b];
}

// The sum of the rows (9 reductions, each in the backend's order; for the
// thermo output only, not the dynamics).
template <class ExecSpace, class View>
Tensor3 sum_virial_rows(const View& w, const char* label) {
  Tensor3 t;
  for (int k = 0; k < 9; ++k) {
    double s = 0;
    Kokkos::parallel_reduce(
        label, Kokkos::RangePolicy<ExecSpace>(0, static_cast<int>(w.extent(0))),
        KOKKOS_LAMBDA(const int i, double& acc) { acc += w(i, k); }, s);
    t.v[k] = s;
  }
  return t;
}

}  // namespace cntdem
