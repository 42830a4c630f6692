#pragma once
// Tapered vdW cutoff: any law times a C2 switching function of the pair distance L,
//   S = 1                                   for L <= L_on,
//   S = 1 - x^3 (10 - 15 x + 6 x^2),        x = (L - L_on) / (L_c - L_on),  for L_on < L < L_c,
// (the quintic "smoothstep": S, S', S'' are continuous at both ends, S(L_c) = 0), so energy
// and force go to zero smoothly at the cutoff L_c instead of jumping there (hard cut, the
// paper: V(L_c) ~ -1.2 meV per pair for the paper tube). Force = -d(V S)/dL exactly.
#include "kokkos_compat.hpp"

namespace cntdem {

// The switch applied to (V, dV/dL) at the taper coordinate x = (L - L_on) / (L_c - L_on) in
// (0, 1); T is the scalar it is evaluated in (kernels/force_precision.hpp).
template <class T>
KOKKOS_INLINE_FUNCTION void apply_taper(const T x, const T inv_width, T& V, T& dVdL) {
  const T x2 = x * x, omx = T(1.0) - x;
  const T S = T(1.0) - x2 * x * (T(10.0) - T(15.0) * x + T(6.0) * x2);
  const T dS = T(-30.0) * x2 * omx * omx * inv_width;
  dVdL = dVdL * S + V * dS;
  V *= S;
}

template <class Law>
struct VdwTapered {
  Law law;
  double cutoff = 0, cutoff2 = 0;  // L_c (the law's cutoff), A
  double L_on = 0, inv_width = 0;  // start of the taper, 1 / (L_c - L_on)

  KOKKOS_INLINE_FUNCTION void energy_at(double L, double& V, double& dVdL) const {
    law.energy_at(L, V, dVdL);
    if (L > L_on) apply_taper((L - L_on) * inv_width, inv_width, V, dVdL);
  }

  KOKKOS_INLINE_FUNCTION void pair(double r2, double& V, double& g) const {
    const double L = math::sqrt(r2);
    double dVdL;
    energy_at(L, V, dVdL);
    g = L > 1e-12 ? -dVdL / L : 0.0;
  }
};

}  // namespace cntdem
