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

template <class MemSpace>
struct VdwEq2Tabulated {
  double four_eps = 0;  // 4 eps', eV
  double A = 0, B = 0;
  double r = 0;         // tube radius, A
  double cutoff = 0, cutoff2 = 0;
  double D_switch = 0;  // = the table's lower end
  double inv_h = 0;     // 1 / grid spacing in D
  int intervals = 0;
  double V_sw = 0, dV_sw = 0, d2V_sw = 0;  // at D_switch (d2V_sw: for reference)
  // per interval: rho_rep cubic (a, b, c, d), then rho_att cubic, in s in [0, 1]
  Kokkos::View<const double* [8], MemSpace> coef;

  KOKKOS_INLINE_FUNCTION void energy(double D, double& V, double& dV) const {
    if (D < D_switch) {
      const double h = D - D_switch;
      V = V_sw + dV_sw * h;
      dV = dV_sw;
      return;
    }
    const double u = (D - D_switch) * inv_h;
    int k = static_cast<int>(u);
    k = k >= intervals ? intervals - 1 : k;  // D at the cutoff lands on the last interval's end
    const double s = u - k;
    const double rr = coef(k, 0) + s * (coef(k, 1) + s * (coef(k, 2) + s * coef(k, 3)));
    const double dr = (coef(k, 1) + s * (2.0 * coef(k, 2) + 3.0 * s * coef(k, 3))) * inv_h;
    const double ra = coef(k, 4) + s * (coef(k, 5) + s * (coef(k, 6) + s * coef(k, 7)));
    const double da = (coef(k, 5) + s * (2.0 * coef(k, 6) + 3.0 * s * coef(k, 7))) * inv_h;
    const double d35 = 1.0 / (D * D * D * math::sqrt(D));  // D^-3.5
    const double d95 = d35 / (D * D * D * D * D * D);       // D^-9.5
    const double inv_D = 1.0 / D;
    V = four_eps * (A * d95 * rr - B * d35 * ra);
    dV = four_eps * (A * d95 * (dr - 9.5 * rr * inv_D) - B * d35 * (da - 3.5 * ra * inv_D));
  }

  // Centre distance L: energy and dV/dL.
  KOKKOS_INLINE_FUNCTION void energy_at(double L, double& V, double& dVdL) const {
    double dV;
    energy(L / r - 2.0, V, dV);
    dVdL = dV / r;
  }

  // Pair at squared distance r2 (< cutoff2): energy and g with force on i = g (x_i - x_j).
  KOKKOS_INLINE_FUNCTION void pair(double r2, double& V, double& g) const {
    const double L = math::sqrt(r2);
    double dVdL;
    energy_at(L, V, dVdL);
    g = L > 1e-12 ? -dVdL / L : 0.0;
  }
};

}  // namespace cntdem
