#pragma once
// Coarse-grained van der Waals contact law between two tube segments, the
// paper's Eq. (1): V(D) = 4 eps' [A / D^9.5 - B / D^3.5], D = L/r - 2.
// Eq. (1) is singular at D = 0 and undefined for D <= 0 (interpenetrating
// tubes), so below D_switch the energy continues as its first-order Taylor
// expansion about D_switch: the force stays at its D_switch value (67 eV/A per
// pair for the paper tube at D_switch = 0.25), energy and force are continuous
// (C1), and an overlap of any depth stores a bounded energy, at most
// V_sw + |dV_sw| (2 + D_switch) per pair (1.6 keV here). The second-order
// expansion used before let the force grow with depth: two tubes created
// crossing 5 A apart then held 186 keV and blew up within 60 steps, damped or
// not (stability case 6, tests/test_interpenetration.cpp). Pairs act for
// L < cutoff (hard cut, as in the paper).
#include "kokkos_compat.hpp"

namespace cntdem {

struct VdwEq1 {
  double four_eps = 0;  // 4 eps', eV
  double A = 0, B = 0;
  double r = 0;         // tube radius, A
  double cutoff2 = 0;   // A^2
  double D_switch = 0;
  double V_sw = 0, dV_sw = 0, d2V_sw = 0;  // Eq. (1) and its derivatives at D_switch (d2V_sw: for reference)

  // Eq. (1) and dV/dD for D > 0.
  KOKKOS_INLINE_FUNCTION void eq1(double D, double& V, double& dV) const {
    const double d35 = 1.0 / (D * D * D * math::sqrt(D));  // D^-3.5
    const double d6 = D * D * D * D * D * D;
    const double d95 = d35 / d6;                             // D^-9.5
    V = four_eps * (A * d95 - B * d35);
    dV = four_eps * (-9.5 * A * d95 + 3.5 * B * d35) / D;
  }
  KOKKOS_INLINE_FUNCTION double eq1_second_derivative(double D) const {
    const double d35 = 1.0 / (D * D * D * math::sqrt(D));
    const double d95 = d35 / (D * D * D * D * D * D);
    return four_eps * (99.75 * A * d95 - 15.75 * B * d35) / (D * D);
  }

  // Energy V(D) and dV/dD including the core continuation (constant force).
  KOKKOS_INLINE_FUNCTION void energy(double D, double& V, double& dV) const {
    if (D >= D_switch) {
      eq1(D, V, dV);
    } else {
      const double h = D - D_switch;
      V = V_sw + dV_sw * h;
      dV = dV_sw;
    }
  }

  // Centre distance L: energy and dV/dL (the interface every law shares, see vdw_taper.hpp).
  KOKKOS_INLINE_FUNCTION void energy_at(double L, double& V, double& dVdL) const {
    double dV;
    energy(L / r - 2.0, V, dV);
    dVdL = dV / r;
  }

  // Pair at squared centre distance r2 (< cutoff2): energy, and the factor g
  // such that the force on element i is g * (x_i - x_j).
  KOKKOS_INLINE_FUNCTION void pair(double r2, double& V, double& g) const {
    const double L = math::sqrt(r2);
    double dV;
    energy(L / r - 2.0, V, dV);
    // coincident centres: the direction is undefined, the force is zero
    g = L > 1e-12 ? -dV / (r * L) : 0.0;
  }

  // Fill the continuation coefficients once the Eq. (1) constants are set.
  void finalize() {
    eq1(D_switch, V_sw, dV_sw);
    d2V_sw = eq1_second_derivative(D_switch);
  }
};

}  // namespace cntdem
