#pragma once
// The bending law of a parallel bond: linear (M = kn Ib theta, the paper), or
// rippling: beyond a critical bending angle theta_c = kappa_c L0 (a critical
// curvature times the bond's rest length) the stiffness drops to a fraction
// r of kn Ib,
//   M(theta) = k theta                          theta <= theta_c
//            = k theta_c + r k (theta - theta_c) theta >  theta_c
//   E(theta) = 1/2 k theta^2, resp. 1/2 k theta_c^2 + k theta_c (theta - theta_c) + 1/2 r k (theta - theta_c)^2,
// so the moment is continuous (E is C1), M = dE/dtheta, and the law is
// elastic: unloading retraces it (the rippled walls of a bent MWCNT flatten
// again). theta is the magnitude of the in-plane (bending) rotation; twist is
// untouched. The bond kernels scale their linear bending moment by
// moment_factor() = M(theta) / (k theta), which is exactly 1 below theta_c.
#include "kokkos_compat.hpp"

namespace cntdem {

struct BendingLaw {
  double critical_curvature = 0;  // 1/A; 0: linear (no rippling)
  double ratio = 1;               // stiffness past the critical angle / kn Ib
  KOKKOS_INLINE_FUNCTION bool linear() const { return !(critical_curvature > 0); }
  // The critical bending angle of a bond of rest length L0.
  KOKKOS_INLINE_FUNCTION double critical_angle(double rest_length) const { return critical_curvature * rest_length; }

  // M(theta) / (k theta) for a bond whose critical angle is theta_c.
  template <class T = double>
  KOKKOS_INLINE_FUNCTION static T moment_factor(T theta, T theta_c, T ratio) {
    if (!(theta > theta_c)) return T(1);
    return ratio + (T(1) - ratio) * theta_c / theta;
  }
  // E(theta) / k past the critical angle (theta > theta_c).
  template <class T = double>
  KOKKOS_INLINE_FUNCTION static T rippled_energy_per_stiffness(T theta, T theta_c, T ratio) {
    const T e = theta - theta_c;
    return theta_c * (T(0.5) * theta_c + e) + T(0.5) * ratio * e * e;
  }
};

}  // namespace cntdem
