#pragma once
// Parallel-bond strength (Potyondy & Cundall 2004, as in PFC3D): the largest
// normal and shear stresses on the bond's disk (radius rb, area A, moments of
// inertia I and J) from its loads, by beam theory:
//   sigma = -F_n/A + |M_b| rb / I,    tau = |F_s|/A + |M_t| rb / J,
// with F_n the normal force (positive = compression, so tension raises sigma),
// F_s the shear force, M_t the twisting and M_b the bending moment. A bond
// whose sigma reaches its tensile strength breaks in tension, else one whose
// tau reaches its shear strength breaks in shear.
#include "vec3.hpp"

namespace cntdem {

enum BondBreakMode : int { kBondIntact = 0, kBondTension = 1, kBondShear = 2 };

struct BondStresses {
  double sigma = 0, tau = 0;  // eV/A^3
};

struct BondStrengthLaw {
  double area = 0, bend_inertia = 0, polar_inertia = 0, radius = 0;  // A, Ib, J, rb of the bond disk

  // Stresses from the force and moment on end j at the contact, along the unit
  // bond normal n (i -> j); the force on j along n is minus the compression.
  KOKKOS_INLINE_FUNCTION BondStresses stresses(const Vec3<double>& force_j, const Vec3<double>& moment_j,
                                               const Vec3<double>& n) const {
    const double fn = dot(force_j, n);  // > 0: j pushed away (compression)
    const Vec3<double> fs = force_j - n * fn;
    const double mt = dot(moment_j, n);
    const Vec3<double> mb = moment_j - n * mt;
    BondStresses s;
    s.sigma = -fn / area + norm(mb) * radius / bend_inertia;
    s.tau = norm(fs) / area + math::fabs(mt) * radius / polar_inertia;
    return s;
  }

  KOKKOS_INLINE_FUNCTION static int mode(const BondStresses& s, double tensile, double shear) {
    if (s.sigma >= tensile) return kBondTension;
    if (s.tau >= shear) return kBondShear;
    return kBondIntact;
  }

  // The elastic energy a bond holds with these loads (stiffnesses kn A, ks A, ks J, kn Ib).
  KOKKOS_INLINE_FUNCTION static double energy(const Vec3<double>& force_j, const Vec3<double>& moment_j,
                                              const Vec3<double>& n, double kn_area, double ks_area, double ks_polar,
                                              double kn_bend) {
    const double fn = dot(force_j, n), mt = dot(moment_j, n);
    const Vec3<double> fs = force_j - n * fn, mb = moment_j - n * mt;
    return 0.5 * (fn * fn / kn_area + dot(fs, fs) / ks_area + mt * mt / ks_polar + dot(mb, mb) / kn_bend);
  }
};

}  // namespace cntdem
