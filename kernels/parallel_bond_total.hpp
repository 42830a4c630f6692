#pragma once
// Parallel-bond force law, total (objective) formulation: a one-element
// geometrically exact (Simo-Reissner) beam between two rigid ends. The strains
// are functions of the current state against a stored reference, so the bond
// has an energy and its forces and torques are exactly -dE/dx, -dE/dphi.
// Derivation and notation: docs/bond_formulations.md.
//
//  - each end carries a bond frame fixed in its body (reference: the frame
//    whose first axis is the bond direction at formation), p = q_i * f_i,
//    r = q_j * f_j in the lab;
//  - bend and twist: theta = log(p^-1 r), the rotation vector of the relative
//    rotation of the two end frames (same components in either end's frame);
//  - stretch and shear: u = Lambda_m^T d - L0 e1, the chord d = x_j - x_i seen
//    from the mid frame m (geodesic midpoint of p and r) minus its rest value;
//  - E = 1/2 [kn A u1^2 + ks A (u2^2 + u3^2) + ks J th1^2 + kn Ib (th2^2 + th3^2)],
//    which is the paper's k_n A du_n, k_s A du_s, k_s J dth_n, k_n I_b dth_s in
//    small strain, and rigid rotations of the whole bond leave it unchanged.
#include "bending_law.hpp"
#include "force_precision.hpp"
#include "parallel_bond.hpp"
#include "vec3.hpp"

namespace cntdem {

// What a total-formulation bond stores: rest length and each end's bond frame
// in that end's body frame (rotate(q_i * frame_i, e1) is the bond direction as
// end i sees it).
struct BondReference {
  double length = 0;
  Quat<double> frame_i, frame_j;
};

// Strains, energy and the loads on both ends (lab frame). The force on end i
// is -force_j; torques are about each element's centre.
struct BondResponse {
  Vec3<double> strain;    // u = (stretch, shear, shear), A, mid-frame components
  Vec3<double> rotation;  // theta = (twist, bend, bend), rad, bond-frame components
  double energy = 0;
  Vec3<double> force_j, torque_i, torque_j;
};

struct ParallelBondTotal {
  // The unit quaternion of the shortest rotation taking e1 = (1,0,0) to the
  // unit vector n (any frame with first axis n would do: the in-plane
  // stiffnesses are isotropic).
  KOKKOS_INLINE_FUNCTION static Quat<double> frame_along(const Vec3<double>& n) {
    const double c = n.x;                       // e1 . n
    if (c < -1.0 + 1e-12) return {0, 0, 1, 0};  // antiparallel: half turn about e2
    // (1 + e1.n, e1 x n) normalised is the half-angle quaternion of the rotation
    return normalized(Quat<double>{1.0 + c, 0.0, -n.z, n.y});
  }

  // Forms the bond stress-free in the given state.
  KOKKOS_INLINE_FUNCTION static BondReference form(const Vec3<double>& xi, const Vec3<double>& xj,
                                                   const Quat<double>& qi, const Quat<double>& qj) {
    const Vec3<double> d = xj - xi;
    BondReference ref;
    ref.length = norm(d);
    const Quat<double> f0 = frame_along(d * (1.0 / ref.length));
    ref.frame_i = normalized(conj(qi) * f0);
    ref.frame_j = normalized(conj(qj) * f0);
    return ref;
  }

  // Rotation vector theta = c(w, s) v of the unit quaternion (w, v), w >= 0,
  // s = |v|, with c = 2 atan2(s, w) / s and cp = (dc/ds) / s. Series below
  // t = s/w = 0.02 (truncation < 1e-17; the closed form loses digits there:
  // in float its cp is off by ~u/t^2, but cp enters the torque only times
  // s^2 ~ t^2, so the torque keeps ~u relative accuracy either way).
  template <class T = double>
  KOKKOS_INLINE_FUNCTION static void log_coefficients(T w, T s2, T& c, T& cp) {
    const T s = math::sqrt(s2);
    if (s < T(0.02) * w) {
      const T t2 = s2 / (w * w);
      c = (T(2.0) / w) * (T(1.0) + t2 * (T(-1.0 / 3) + t2 * (T(1.0 / 5) + t2 * (T(-1.0 / 7) + t2 * T(1.0 / 9)))));
      cp = (T(2.0) / (w * w * w)) *
           (T(-2.0 / 3) + t2 * (T(4.0 / 5) + t2 * (T(-6.0 / 7) + t2 * (T(8.0 / 9) - t2 * T(10.0 / 11)))));
    } else {
      const T at = math::atan2(s, w);
      c = T(2.0) * at / s;
      cp = T(2.0) * (w * s / (w * w + s2) - at) / (s * s2);
    }
  }

  // xj: end j's position as seen from end i (minimum image already applied).
  // The geometry -- chord, end frames, their relative rotation, the mid frame
  // and the strain u = Lambda_m^T d - L0 e1 -- is formed in double in every
  // mode: u is a small difference of lengths ~L0 and rel a rotation close to
  // identity, which float would resolve only to ~1e-7 L0 and ~1e-7 rad. The
  // law (rotation vector, stiffnesses, the gradient's frame changes, the
  // energy) runs in T from those values (kernels/force_precision.hpp).
  template <class T = double>
  KOKKOS_INLINE_FUNCTION static BondResponse evaluate(const Vec3<double>& xi, const Vec3<double>& xj,
                                                      const Quat<double>& qi, const Quat<double>& qj,
                                                      const BondReference& ref, const BondStiffness& k,
                                                      const BendingLaw& bending = BendingLaw{}) {
    const Vec3<double> d = xj - xi;
    const Quat<double> p = qi * ref.frame_i;
    Quat<double> r = qj * ref.frame_j;
    Quat<double> rel = conj(p) * r;  // relative rotation, in end i's bond frame
    if (rel.w < 0) {                 // same rotation, shorter way round
      r = {-r.w, -r.x, -r.y, -r.z};
      rel = {-rel.w, -rel.x, -rel.y, -rel.z};
    }
    // stretch and shear in the mid frame m = (p + r) / |p + r|
    const Quat<double> m = normalized(Quat<double>{p.w + r.w, p.x + r.x, p.y + r.y, p.z + r.z});
    const Vec3<double> dm = rotate_inverse(m, d);
    const Vec3<double> u{dm.x - ref.length, dm.y, dm.z};
    const Quat<double> e = r * conj(p);  // lab relative rotation, e.w = rel.w
    return respond<T>(vec_cast<T>(d), quat_cast<T>(p), quat_cast<T>(rel), quat_cast<T>(m), quat_cast<T>(e), u, k,
                      bending.linear() ? -1.0 : bending.critical_angle(ref.length), bending.ratio);
  }

  // The law in T from the geometry of evaluate().
  template <class T>
  KOKKOS_INLINE_FUNCTION static BondResponse respond(const Vec3<T>& d, const Quat<T>& p, const Quat<T>& rel,
                                                     const Quat<T>& m, const Quat<T>& e, const Vec3<double>& u_d,
                                                     const BondStiffness& k, double critical_angle = -1,
                                                     double ripple_ratio = 1) {
    BondResponse out;
    // --- bend and twist: theta = log(rel) -----------------------------------
    const Vec3<T> v{rel.x, rel.y, rel.z};
    const T w = rel.w, s2 = dot(v, v);
    T c, cp;
    log_coefficients<T>(w, s2, c, cp);
    const Vec3<T> th = v * c;
    // bending past the critical angle (rippling, kernels/bending_law.hpp):
    // dE/dtheta keeps its direction and scales by M(theta) / (k theta)
    T bend_factor = T(1), bend_energy = T(-1);  // -1: linear, 1/2 k theta^2
    if (critical_angle >= 0) {
      const T tb = math::sqrt(th.y * th.y + th.z * th.z), tc = static_cast<T>(critical_angle);
      if (tb > tc) {
        const T r = static_cast<T>(ripple_ratio);
        bend_factor = BendingLaw::moment_factor<T>(tb, tc, r);
        bend_energy = static_cast<T>(k.kn_bend) * BendingLaw::rippled_energy_per_stiffness<T>(tb, tc, r);
      }
    }
    const Vec3<T> mom{static_cast<T>(k.ks_polar) * th.x, static_cast<T>(k.kn_bend) * bend_factor * th.y,
                      static_cast<T>(k.kn_bend) * bend_factor * th.z};  // dE/dtheta
    // dE/dx for rel -> rel + 1/2 (0, x) rel, i.e. for a rotation x (bond-frame
    // components) of end j relative to end i: (d theta / dx)^T mom
    const Vec3<T> g_rel = mom * (T(0.5) * c * w) + cross(v, mom) * (T(0.5) * c) +
                          v * (dot(mom, v) * (T(1.0) / (w * w + s2) + T(0.5) * cp * w));
    const Vec3<T> t_rel = rotate(p, g_rel);  // lab frame

    // --- stretch and shear ---------------------------------------------------
    const Vec3<T> u = vec_cast<T>(u_d);
    const Vec3<T> f{static_cast<T>(k.kn_area) * u.x, static_cast<T>(k.ks_area) * u.y,
                    static_cast<T>(k.ks_area) * u.z};  // dE/du
    const Vec3<T> fm = rotate(m, f);                   // dE/dx_j, lab
    // a rotation beta of the mid frame changes E by beta . (fm x d); the mid
    // frame turns by 1/2 (phi_i + phi_j) + 1/2 g x (phi_i - phi_j) with
    // g = vec(e) / (1 + e.w), e = r p^-1 (lab relative rotation, e.w = rel.w)
    const Vec3<T> tau = cross(fm, d);
    const Vec3<T> g = Vec3<T>{e.x, e.y, e.z} * (T(1.0) / (T(1.0) + e.w));
    const Vec3<T> tau_g = cross(tau, g);

    out.strain = u_d;
    out.rotation = vec_cast<double>(th);
    out.energy = bend_energy < T(0) ? static_cast<double>(T(0.5) * (dot(u, f) + dot(th, mom)))
                                    : static_cast<double>(T(0.5) * (dot(u, f) + th.x * mom.x) + bend_energy);
    out.force_j = vec_cast<double>(-fm);
    out.torque_i = vec_cast<double>(t_rel - (tau + tau_g) * T(0.5));
    out.torque_j = vec_cast<double>(-t_rel - (tau - tau_g) * T(0.5));
    return out;
  }
};

}  // namespace cntdem
