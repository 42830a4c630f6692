#pragma once
// The simulation box and its periodic directions. Every pair displacement in
// the physics kernels (bonds, vdW, neighbour search) goes through
// minimum_image(), so a non-periodic box costs one branch per direction and a
// periodic one gives bonds and vdW pairs across the boundary the same forces
// as the unwrapped copy.
#include "vec3.hpp"

namespace cntdem {

struct PeriodicBox {
  double lo[3] = {0, 0, 0};      // lower corner, A
  double length[3] = {0, 0, 0};  // edge lengths, A (only meaningful where periodic)
  int periodic[3] = {0, 0, 0};

  KOKKOS_INLINE_FUNCTION bool any_periodic() const { return periodic[0] || periodic[1] || periodic[2]; }

  // The shortest image of the displacement d (= x_j - x_i).
  KOKKOS_INLINE_FUNCTION double image(const int c, double d) const {
    if (periodic[c]) d -= length[c] * math::floor(d / length[c] + 0.5);
    return d;
  }
  KOKKOS_INLINE_FUNCTION Vec3<double> minimum_image(const Vec3<double>& d) const {
    return {image(0, d.x), image(1, d.y), image(2, d.z)};
  }
  KOKKOS_INLINE_FUNCTION void minimum_image(double& dx, double& dy, double& dz) const {
    dx = image(0, dx);
    dy = image(1, dy);
    dz = image(2, dz);
  }
  // Position folded into [lo, lo + length) along the periodic directions.
  KOKKOS_INLINE_FUNCTION double wrap(const int c, double x) const {
    if (periodic[c]) x -= length[c] * math::floor((x - lo[c]) / length[c]);
    return x;
  }
};

// The minimum image of a PeriodicBox in the form the per-step pair loops use: the inverse
// edges are computed once on the host, so a displacement costs a multiplication where
// PeriodicBox::image divides (two divisions per pair in a film periodic in x and y, ~10 cycles
// of divider throughput per pair on a CPU). floor(d * (1/L) + 0.5) can differ from
// floor(d / L + 0.5) only within an ulp of a half-box displacement (|d| = L/2 + kL), and the
// result d - L k is computed alike, so every displacement shorter than ~L/2 -- every bond,
// every pair the neighbour list holds (|d| < cutoff + skin < L/2, checked), every move since
// a build -- gets the same bits as with PeriodicBox::image.
struct BoxImage {
  double length[3] = {0, 0, 0}, inv_length[3] = {0, 0, 0};
  int periodic[3] = {0, 0, 0};

  BoxImage() = default;
  explicit BoxImage(const PeriodicBox& b) {
    for (int c = 0; c < 3; ++c) {
      length[c] = b.length[c];
      periodic[c] = b.periodic[c];
      inv_length[c] = b.periodic[c] ? 1.0 / b.length[c] : 0.0;
    }
  }
  KOKKOS_INLINE_FUNCTION bool any_periodic() const { return periodic[0] || periodic[1] || periodic[2]; }
  KOKKOS_INLINE_FUNCTION double image(const int c, double d) const {
    if (periodic[c]) d -= length[c] * math::floor(d * inv_length[c] + 0.5);
    return d;
  }
  KOKKOS_INLINE_FUNCTION Vec3<double> minimum_image(const Vec3<double>& d) const {
    return {image(0, d.x), image(1, d.y), image(2, d.z)};
  }
  KOKKOS_INLINE_FUNCTION void minimum_image(double& dx, double& dy, double& dz) const {
    dx = image(0, dx);
    dy = image(1, dy);
    dz = image(2, dz);
  }
};

}  // namespace cntdem
