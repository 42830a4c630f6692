#pragma once
// Parallel-bond force law (Potyondy & Cundall 2004, as in PFC3D), incremental
// formulation. A bond is an elastic disk at the contact plane carrying a normal
// force, a shear force, a twisting moment and a bending moment. Each step the
// stored vectors are first carried along with the contact frame (tilt of the
// normal, mean spin about it), then incremented from the relative motion at
// the contact during the last step.
#include "bending_law.hpp"
#include "force_precision.hpp"
#include "vec3.hpp"

namespace cntdem {

// What a bond remembers between steps. Forces and moments act on end j
// (end 1); end i receives the opposite force and moment.
struct BondMemory {
  Vec3<double> normal;       // unit normal i -> j at the last update
  double normal_force = 0;   // along normal, positive = compression pushes j away
  Vec3<double> shear_force;  // in the contact plane
  double twist_moment = 0;   // about normal
  Vec3<double> bend_moment;  // in the contact plane
};

struct BondStiffness {
  double kn_area, ks_area, ks_polar, kn_bend;  // kn*A, ks*A, ks*J, kn*Ib
};

// Relative kinematics of the two ends at the current positions, with the
// velocities of the last position update (leapfrog half step).
struct BondKinematics {
  Vec3<double> xi, xj, vi, vj, wi, wj;
};

struct ParallelBondIncremental {
  // Advances the bond memory by one step of length dt and returns it. T is the
  // scalar of the spring law (kernels/force_precision.hpp): the frame transport
  // of the stored vectors stays in double in every mode, because it multiplies
  // the memory itself each step (a float rounding there, of ~1e-7 relative,
  // would compound as (1 + 1e-7)^steps); only the increments -- stiffness times
  // the relative motion at the contact -- are formed in T and added in double.
  // Forced inline: GCC otherwise calls it per bond with the memory passed through the stack
  // (measured on the ring: the call was a sixth of the step).
  template <class T = double>
  KOKKOS_FORCEINLINE_FUNCTION static BondMemory update(const BondMemory& old, const BondKinematics& k,
                                                       const BondStiffness& s, double dt) {
    BondMemory m = old;
    const Vec3<double> d = k.xj - k.xi;
    const double len = norm(d);
    const Vec3<double> n = d * (1.0 / len);

    // Carry the stored in-plane vectors with the contact frame: tilt from the
    // old normal to the new one, then the mean spin of the two ends about it.
    const Vec3<double> tilt = cross(old.normal, n);
    const double c_tilt = dot(old.normal, n);
    // (a flip of more than 120 degrees in one step only happens once a run is
    // already unstable: the vectors are then left as they are, not divided by ~0)
    if (c_tilt > -0.5) {
      m.shear_force = rotate_between(m.shear_force, tilt, c_tilt);
      m.bend_moment = rotate_between(m.bend_moment, tilt, c_tilt);
    }
    const double spin = 0.5 * dot(k.wi + k.wj, n) * dt;
    double ss, cs;
    sin_cos(spin, ss, cs);
    m.shear_force = rotate_about(m.shear_force, n, cs, ss);
    m.bend_moment = rotate_about(m.bend_moment, n, cs, ss);
    // Keep them exactly in the plane (round-off would otherwise accumulate).
    m.shear_force -= n * dot(m.shear_force, n);
    m.bend_moment -= n * dot(m.bend_moment, n);
    m.normal = n;

    // Relative velocity of j with respect to i at the contact point (the
    // midpoint: all elements of a tube are identical spheres).
    const Vec3<double> xc = (k.xi + k.xj) * 0.5;
    const Vec3<double> vc = (k.vj + cross(k.wj, xc - k.xj)) - (k.vi + cross(k.wi, xc - k.xi));
    // the spring law in T, from the relative motion computed in double
    const Vec3<T> vct = vec_cast<T>(vc), nt = vec_cast<T>(n), dw = vec_cast<T>(k.wj - k.wi);
    const T dtt = static_cast<T>(dt);
    const T dun = dot(vct, nt) * dtt;
    const Vec3<T> dus = (vct - nt * dot(vct, nt)) * dtt;
    const Vec3<T> dth = dw * dtt;
    const T dthn = dot(dth, nt);
    const Vec3<T> dths = dth - nt * dthn;

    m.normal_force -= static_cast<double>(static_cast<T>(s.kn_area) * dun);
    m.shear_force -= vec_cast<double>(dus * static_cast<T>(s.ks_area));
    m.twist_moment -= static_cast<double>(static_cast<T>(s.ks_polar) * dthn);
    m.bend_moment -= vec_cast<double>(dths * static_cast<T>(s.kn_bend));
    return m;
  }

  KOKKOS_INLINE_FUNCTION static Vec3<double> force_on_j(const BondMemory& m) {
    return m.normal * m.normal_force + m.shear_force;
  }
  KOKKOS_INLINE_FUNCTION static Vec3<double> moment_on_j(const BondMemory& m) {
    return m.normal * m.twist_moment + m.bend_moment;
  }
  // With a rippling bending law (kernels/bending_law.hpp): the stored bending
  // moment stays the linear one, kn Ib times the bending angle the increments
  // add up to, so the angle is |M_b| / (kn Ib); the moment the bond exerts is
  // that one scaled by M(theta) / (k theta). critical_angle < 0: linear.
  KOKKOS_INLINE_FUNCTION static double bend_angle(const BondMemory& m, const BondStiffness& s) {
    return norm(m.bend_moment) / s.kn_bend;
  }
  KOKKOS_INLINE_FUNCTION static Vec3<double> moment_on_j(const BondMemory& m, const BondStiffness& s,
                                                         double critical_angle, double ratio) {
    if (critical_angle < 0) return moment_on_j(m);
    const double f = BendingLaw::moment_factor(bend_angle(m, s), critical_angle, ratio);
    return m.normal * m.twist_moment + m.bend_moment * f;
  }
  // Elastic energy stored in the bond springs (evaluated in T).
  template <class T = double>
  KOKKOS_INLINE_FUNCTION static double energy(const BondMemory& m, const BondStiffness& s) {
    const T fn = static_cast<T>(m.normal_force), tw = static_cast<T>(m.twist_moment);
    const Vec3<T> sf = vec_cast<T>(m.shear_force), bm = vec_cast<T>(m.bend_moment);
    return static_cast<double>(T(0.5) *
                               (fn * fn / static_cast<T>(s.kn_area) + dot(sf, sf) / static_cast<T>(s.ks_area) +
                                tw * tw / static_cast<T>(s.ks_polar) + dot(bm, bm) / static_cast<T>(s.kn_bend)));
  }
  // The energy with a rippling bending law (critical_angle < 0: linear).
  KOKKOS_INLINE_FUNCTION static double energy(const BondMemory& m, const BondStiffness& s, double critical_angle,
                                              double ratio) {
    const double theta = critical_angle < 0 ? 0.0 : bend_angle(m, s);
    if (!(theta > critical_angle)) return energy(m, s);
    const double fn = m.normal_force, tw = m.twist_moment;
    return 0.5 * (fn * fn / s.kn_area + dot(m.shear_force, m.shear_force) / s.ks_area + tw * tw / s.ks_polar) +
           s.kn_bend * BendingLaw::rippled_energy_per_stiffness(theta, critical_angle, ratio);
  }
};

}  // namespace cntdem
