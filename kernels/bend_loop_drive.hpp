#pragma once
// Kinematic driver that bends a straight tube into a loop whose ends overlap
// side by side: every element follows a helix whose turning rate and rise per
// turn grow smoothly from zero (straight) to their final values. Prescribing
// the whole path (positions and orientations) makes the bonds accumulate the
// bending strain of the path through their ordinary incremental update, at
// any speed, with no inertial transients; the helix rise keeps the two ends
// one wall-to-wall spacing apart so they come to rest inside vdW range.
#include "system_state.hpp"
#include "vec3.hpp"

namespace cntdem {

struct BendLoopDrive {
  int first = 0, count = 0;  // the tube's element id range
  double spacing = 0;        // element spacing along the straight tube, A
  Vec3<double> center;       // centre of the straight tube, A
  Quat<double> frame;        // tube frame: body x = tube axis (the elements' initial orientation)
  double kappa_final = 0;    // final turning angle per arc length, 1/A
  double rise_final = 0;     // final rise per radian of turning, A

  // Local helix at progress lambda in [0,1]: position and orientation of the
  // element at arc length s from the tube centre (tube frame coordinates).
  KOKKOS_INLINE_FUNCTION void path(double s, double lambda, Vec3<double>& p, Quat<double>& ql) const {
    const double kappa = lambda * kappa_final;
    const double b = lambda * rise_final;
    if (kappa * s * kappa * s < 1e-300 || kappa <= 0) {
      p = {s, 0, 0};
      ql = {1, 0, 0, 0};
      return;
    }
    const double phi = kappa * s;                        // turning angle, the helix parameter
    const double bk = b * kappa;                         // sin of the helix tilt
    const double a = math::sqrt(1.0 - bk * bk) / kappa;  // helix radius
    const double sh = math::sin(0.5 * phi);
    p = {a * math::sin(phi), 2.0 * a * sh * sh, b * phi};
    // frame = Rz(phi) * Ry(-tilt): body x along the tangent, body y toward the axis
    const double tilt = math::atan2(bk, math::sqrt(1.0 - bk * bk));
    const Quat<double> rz{math::cos(0.5 * phi), 0, 0, math::sin(0.5 * phi)};
    const Quat<double> ry{math::cos(-0.5 * tilt), 0, math::sin(-0.5 * tilt), 0};
    ql = rz * ry;
  }

  // Sets velocities so that the next leapfrog update lands exactly on the
  // path at progress lambda_next.
  template <class ExecSpace>
  void apply(const SystemState<ExecSpace>& s, double lambda_next, double dt) const {
    auto x = s.x, v = s.v, w = s.omega;
    auto q = s.q;  // a different View type: one auto declaration deduces one type
    auto mask = s.dof_mask;
    auto index = s.index;
    const BendLoopDrive d = *this;
    Kokkos::parallel_for(
        "cntdem::actions::bend_loop", Kokkos::RangePolicy<ExecSpace>(first, first + count), KOKKOS_LAMBDA(const int i) {
          const double sarc = (index(i) - 0.5 * (d.count - 1)) * d.spacing;
          Vec3<double> p;
          Quat<double> ql;
          d.path(sarc, lambda_next, p, ql);
          const Vec3<double> target = d.center + rotate(d.frame, p);
          const Quat<double> qt = d.frame * ql;
          const Quat<double> qc{q(i, 0), q(i, 1), q(i, 2), q(i, 3)};
          const Vec3<double> rot = rotation_vector(qt * conj(qc));
          mask(i) = kDofAll;
          v(i, 0) = (target.x - x(i, 0)) / dt;
          v(i, 1) = (target.y - x(i, 1)) / dt;
          v(i, 2) = (target.z - x(i, 2)) / dt;
          w(i, 0) = rot.x / dt;
          w(i, 1) = rot.y / dt;
          w(i, 2) = rot.z / dt;
        });
  }
};

}  // namespace cntdem
