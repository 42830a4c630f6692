#pragma once
// The scalar type of the force laws. The scene's [precision] forces = "double"
// (default, the paper's baseline) evaluates everything in double; "mixed"
// evaluates the force laws (bond springs of both formulations, the vdW contact
// law and its taper) in float. In both modes the element state, the relative
// kinematics the laws start from (minimum-image displacements, bond strains,
// relative rotations, the vdW surface distance D) and every sum stay double:
// the laws are templated on the scalar T and fed values cast from double, and
// their results are cast back before they are accumulated.
#include <cfloat>

#include "vec3.hpp"

namespace cntdem {

template <class T, class U>
KOKKOS_INLINE_FUNCTION Vec3<T> vec_cast(const Vec3<U>& v) {
  return {static_cast<T>(v.x), static_cast<T>(v.y), static_cast<T>(v.z)};
}
template <class T, class U>
KOKKOS_INLINE_FUNCTION Quat<T> quat_cast(const Quat<U>& q) {
  return {static_cast<T>(q.w), static_cast<T>(q.x), static_cast<T>(q.y), static_cast<T>(q.z)};
}

// Error budget of a float-evaluated law (host side: tests, the refusal rules
// of run/precision_policy.hpp). unit_roundoff u = 2^-24 = FLT_EPSILON / 2.
// Every law's longest chain of rounded operations from its (double, exact to
// float rounding) inputs to a force component has fewer than 24 operations
// (vdW Eq. (1): cast of D, sqrt, 4 multiplications and a division for D^-3.5,
// 5 more and a division for D^-9.5, 3 products with the constants, the sum, 9.5
// and 3.5, the division by D, by r and the cast back: 21), so by the standard
// bound |fl(f) - f| <= gamma_n |f|_terms, gamma_n = n u / (1 - n u), each force
// term is off by at most law_relative_error() times the magnitude of the
// largest partial term it is made of (not of the possibly cancelled result).
struct FloatLawBudget {
  static constexpr double unit_roundoff = FLT_EPSILON / 2;  // 5.96e-8
  static constexpr int chain_length = 24;
  static constexpr double law_relative_error = chain_length * unit_roundoff / (1 - chain_length * unit_roundoff);
};

}  // namespace cntdem
