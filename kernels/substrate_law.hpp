#pragma once
// The substrate law on the device: a tube element's coarse-grained vdW energy
// against a flat graphite half-space, as a function of the height H of its
// centre above the surface (host tabulation and derivation:
// src/params/substrate_law.hpp). With D = (H - r) / r,
//   V(D) = P_rep D^-8.5 rho_rep(D) - P_att D^-2.5 rho_att(D),
// rho_rep, rho_att the tabulated C2 splines; dV/dD is this interpolant's
// derivative, so the force is -dV/dH of the energy actually used. Below the
// core switch D_lo the energy continues linearly (a constant repulsion, as
// the tube-tube law does); past the cutoff there is no interaction, and the
// energy is shifted by V(D_cut) so that it is continuous there.
#include "kokkos_compat.hpp"

namespace cntdem {

template <class MemSpace>
struct SubstrateLaw {
  double r = 0;                 // tube radius, A
  double P_rep = 0, P_att = 0;  // eV
  double D_lo = 0, D_cut = 0, inv_h = 0;
  int intervals = 0;
  double V_sw = 0, dV_sw = 0;  // at D_lo
  double V_cut = 0;            // the shift: V(D_cut)
  // per interval: rho_rep cubic (a, b, c, d), then rho_att cubic, in s in [0, 1]
  Kokkos::View<const double* [8], MemSpace> coef;

  // Unshifted V(D) and dV/dD.
  KOKKOS_INLINE_FUNCTION void energy(double D, double& V, double& dV) const {
    if (D < D_lo) {
      V = V_sw + dV_sw * (D - D_lo);
      dV = dV_sw;
      return;
    }
    const double u = (D - D_lo) * inv_h;
    int k = static_cast<int>(u);
    k = k >= intervals ? intervals - 1 : k;
    const double s = u - k;
    const double rr = coef(k, 0) + s * (coef(k, 1) + s * (coef(k, 2) + s * coef(k, 3)));
    const double dr = (coef(k, 1) + s * (2.0 * coef(k, 2) + 3.0 * s * coef(k, 3))) * inv_h;
    const double ra = coef(k, 4) + s * (coef(k, 5) + s * (coef(k, 6) + s * coef(k, 7)));
    const double da = (coef(k, 5) + s * (2.0 * coef(k, 6) + 3.0 * s * coef(k, 7))) * inv_h;
    const double p25 = 1.0 / (D * D * math::sqrt(D));  // D^-2.5
    const double p85 = p25 / (D * D * D * D * D * D);  // D^-8.5
    V = P_rep * p85 * rr - P_att * p25 * ra;
    dV = P_rep * p85 * (dr - 8.5 * rr / D) - P_att * p25 * (da - 2.5 * ra / D);
  }

  // An element whose centre is H above the surface: false beyond the cutoff,
  // else its (shifted) energy and dV/dH.
  KOKKOS_INLINE_FUNCTION bool at_height(double H, double& V, double& dVdH) const {
    const double D = H / r - 1.0;
    if (!(D < D_cut)) return false;
    double dV;
    energy(D, V, dV);
    V -= V_cut;
    dVdH = dV / r;
    return true;
  }
};

// The wall: the plane x[axis] = height(t), with the tubes on the side `sign`
// (+1: above it); it moves along its normal at `velocity` (towards the tubes
// when positive).
struct SubstrateWall {
  int axis = 2;
  double sign = 1;
  double height = 0;    // A, at t = 0
  double velocity = 0;  // A/ps
  KOKKOS_INLINE_FUNCTION double height_at(double t) const { return height + sign * velocity * t; }
  // Height of a point above the surface at time t.
  KOKKOS_INLINE_FUNCTION double above(double coordinate, double t) const { return sign * (coordinate - height_at(t)); }
};

}  // namespace cntdem
