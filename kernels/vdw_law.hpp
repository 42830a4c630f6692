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

// T: the scalar the law is evaluated in (kernels/force_precision.hpp); the
// loops use VdwEq1 (double), mixed precision a VdwEq1T<float> inside
// VdwLawFloat (kernels/vdw_law_float.hpp).
template <class T>
struct VdwEq1T {
  T four_eps = 0;  // 4 eps', eV
  T A = 0, B = 0;
  T r = 0;             // tube radius, A
  double cutoff2 = 0;  // A^2 (compared with the double r2 of the pair loops)
  T D_switch = 0;
  T V_sw = 0, dV_sw = 0, d2V_sw = 0;  // Eq. (1) and its derivatives at D_switch (d2V_sw: for reference)

  // Eq. (1) and dV/dD for D > 0.
  // One division and one square root (not three and one): the pair loops evaluate it per pair.
  KOKKOS_INLINE_FUNCTION void eq1(T D, T& V, T& dV) const {
    const T u = T(1.0) / D;
    const T u3 = u * u * u;
    const T d35 = u3 * math::sqrt(u);  // D^-3.5
    const T d95 = d35 * (u3 * u3);     // D^-9.5
    V = four_eps * (A * d95 - B * d35);
    dV = four_eps * (T(-9.5) * A * d95 + T(3.5) * B * d35) * u;
  }
  KOKKOS_INLINE_FUNCTION T eq1_second_derivative(T D) const {
    const T d35 = T(1.0) / (D * D * D * math::sqrt(D));
    const T d95 = d35 / (D * D * D * D * D * D);
    return four_eps * (T(99.75) * A * d95 - T(15.75) * B * d35) / (D * D);
  }

  // Energy V(D) and dV/dD including the core continuation (constant force).
  KOKKOS_INLINE_FUNCTION void energy(T D, T& V, T& dV) const {
    if (D >= D_switch) {
      eq1(D, V, dV);
    } else {
      const T h = D - D_switch;
      V = V_sw + dV_sw * h;
      dV = dV_sw;
    }
  }

  // Centre distance L: energy and dV/dL (the interface every law shares, see vdw_taper.hpp).
  KOKKOS_INLINE_FUNCTION void energy_at(T L, T& V, T& dVdL) const {
    T dV;
    energy(L / r - T(2.0), V, dV);
    dVdL = dV / r;
  }

  // Pair at squared centre distance r2 (< cutoff2): energy, and the factor g
  // such that the force on element i is g * (x_i - x_j).
  KOKKOS_INLINE_FUNCTION void pair(T r2, T& V, T& g) const {
    const T L = math::sqrt(r2);
    T dV;
    energy(L / r - T(2.0), V, dV);
    // coincident centres: the direction is undefined, the force is zero
    g = L > T(1e-12) ? -dV / (r * L) : T(0.0);
  }

  // Fill the continuation coefficients once the Eq. (1) constants are set.
  void finalize() {
    eq1(D_switch, V_sw, dV_sw);
    d2V_sw = eq1_second_derivative(D_switch);
  }

  // The same law in another scalar (its constants rounded once).
  template <class U>
  VdwEq1T<U> in() const {
    VdwEq1T<U> o;
    o.four_eps = static_cast<U>(four_eps);
    o.A = static_cast<U>(A);
    o.B = static_cast<U>(B);
    o.r = static_cast<U>(r);
    o.cutoff2 = cutoff2;
    o.D_switch = static_cast<U>(D_switch);
    o.V_sw = static_cast<U>(V_sw);
    o.dV_sw = static_cast<U>(dV_sw);
    o.d2V_sw = static_cast<U>(d2V_sw);
    return o;
  }
};

using VdwEq1 = VdwEq1T<double>;

}  // namespace cntdem
