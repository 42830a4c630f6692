#pragma once
// vdW contact law from the exact surface integral Eq. (2), tabulated once per tube type on
// the host (src/params/vdw_eq2_table.hpp) and interpolated here:
//   V(D) = 4 eps' [A D^-9.5 rho_rep(D) - B D^-3.5 rho_att(D)],  D = L/r - 2,
// with rho_rep, rho_att the smooth factors Eq. (2)/Eq. (1) of each part, as C2 cubic splines on
// a uniform D grid. Same cost class as Eq. (1): its power laws plus two cubic polynomials.
// dV/dD is the derivative of this interpolant, so force = -grad of the energy actually used.
// Below D_switch the energy continues as the first-order Taylor expansion of the tabulated
// law about D_switch, exactly as VdwEq1 does: a constant, finite repulsion for D <= 0 and a
// bounded energy for any overlap (never NaN; see vdw_law.hpp for why not second order).
#include "kokkos_compat.hpp"

namespace cntdem {

// T: the scalar the law is evaluated in (kernels/force_precision.hpp); the table is stored in T.
template <class MemSpace, class T>
struct VdwEq2TabulatedT {
  T four_eps = 0;  // 4 eps', eV
  T A = 0, B = 0;
  T r = 0;      // tube radius, A
  T inv_r = 0;  // 1 / r (the pair loops multiply: a division costs ~10x a product)
  double cutoff = 0, cutoff2 = 0;
  T D_switch = 0;  // = the table's lower end
  T inv_h = 0;     // 1 / grid spacing in D
  int intervals = 0;
  T V_sw = 0, dV_sw = 0, d2V_sw = 0;  // at D_switch (d2V_sw: for reference)
  // per interval: rho_rep cubic (a, b, c, d), then rho_att cubic, in s in [0, 1]
  Kokkos::View<const T* [8], MemSpace> coef;

  KOKKOS_INLINE_FUNCTION void energy(T D, T& V, T& dV) const {
    if (D < D_switch) {
      const T h = D - D_switch;
      V = V_sw + dV_sw * h;
      dV = dV_sw;
      return;
    }
    const T u = (D - D_switch) * inv_h;
    int k = static_cast<int>(u);
    k = k >= intervals ? intervals - 1 : k;  // D at the cutoff lands on the last interval's end
    const T s = u - k;
    const T rr = coef(k, 0) + s * (coef(k, 1) + s * (coef(k, 2) + s * coef(k, 3)));
    const T dr = (coef(k, 1) + s * (T(2.0) * coef(k, 2) + T(3.0) * s * coef(k, 3))) * inv_h;
    const T ra = coef(k, 4) + s * (coef(k, 5) + s * (coef(k, 6) + s * coef(k, 7)));
    const T da = (coef(k, 5) + s * (T(2.0) * coef(k, 6) + T(3.0) * s * coef(k, 7))) * inv_h;
    const T inv_D = T(1.0) / D;  // the only division
    const T inv_D3 = inv_D * inv_D * inv_D;
    const T d35 = inv_D3 * math::sqrt(inv_D);  // D^-3.5
    const T d95 = d35 * inv_D3 * inv_D3;       // D^-9.5
    V = four_eps * (A * d95 * rr - B * d35 * ra);
    dV = four_eps * (A * d95 * (dr - T(9.5) * rr * inv_D) - B * d35 * (da - T(3.5) * ra * inv_D));
  }

  // Centre distance L: energy and dV/dL.
  KOKKOS_INLINE_FUNCTION void energy_at(T L, T& V, T& dVdL) const {
    T dV;
    energy(L * inv_r - T(2.0), V, dV);
    dVdL = dV * inv_r;
  }

  // Pair at squared distance r2 (< cutoff2): energy and g with force on i = g (x_i - x_j).
  KOKKOS_INLINE_FUNCTION void pair(T r2, T& V, T& g) const {
    const T L = math::sqrt(r2);
    T dVdL;
    energy_at(L, V, dVdL);
    g = L > T(1e-12) ? -dVdL / L : T(0.0);
  }
};

template <class MemSpace>
using VdwEq2Tabulated = VdwEq2TabulatedT<MemSpace, double>;

}  // namespace cntdem
