#pragma once
// Gathers per-bond loads onto the elements through the element->bond
// incidence list, for either bond formulation. Each bond stores the force on
// end j, acting at the contact point, and the moment on end j about that
// point; end i receives the opposite of both. The moment of the force about
// each element's centre is added here, so every bond's loads conserve linear
// and angular momentum by construction. The gather is per element, so sums are
// in a fixed order on every backend (bitwise-reproducible, no atomics).
#include "system_state.hpp"
#include "vec3.hpp"

namespace cntdem {

// force/torque += bond contributions (assign: force/torque = bond contributions).
template <class ExecSpace>
void gather_bond_loads(const SystemState<ExecSpace>& s, const typename SystemState<ExecSpace>::Vec& force_j,
                       const typename SystemState<ExecSpace>::Vec& moment_j,
                       const typename SystemState<ExecSpace>::Vec& contact, const bool assign = false) {
  auto x = s.x, f = s.force, t = s.torque;
  auto offsets = s.incidence_offsets, inc = s.incidence;
  auto fj = force_j, mj = moment_j, xc = contact;
  const BoxImage box(s.box);
  Kokkos::parallel_for(
      "cntdem::bond::gather", Kokkos::RangePolicy<ExecSpace>(0, s.n), KOKKOS_LAMBDA(const int e) {
        const Vec3<double> xe{x(e, 0), x(e, 1), x(e, 2)};
        Vec3<double> fe, te;
        for (int k = offsets(e); k < offsets(e + 1); ++k) {
          const int b = inc(k) >> 1;
          const double sign = (inc(k) & 1) ? 1.0 : -1.0;  // end j gets +, end i gets -
          const Vec3<double> fb = Vec3<double>{fj(b, 0), fj(b, 1), fj(b, 2)} * sign;
          const Vec3<double> mb = Vec3<double>{mj(b, 0), mj(b, 1), mj(b, 2)} * sign;
          const Vec3<double> lever = box.minimum_image(Vec3<double>{xc(b, 0), xc(b, 1), xc(b, 2)} - xe);
          fe += fb;
          te += mb + cross(lever, fb);
        }
        // assign: the pipeline's first write of the step, in place of clearing the arrays
        // (0 + x: the same bits as adding to a cleared array, -0 included)
        const Vec3<double> f0 = assign ? Vec3<double>{} : Vec3<double>{f(e, 0), f(e, 1), f(e, 2)};
        const Vec3<double> t0 = assign ? Vec3<double>{} : Vec3<double>{t(e, 0), t(e, 1), t(e, 2)};
        f(e, 0) = f0.x + fe.x;
        f(e, 1) = f0.y + fe.y;
        f(e, 2) = f0.z + fe.z;
        t(e, 0) = t0.x + te.x;
        t(e, 1) = t0.y + te.y;
        t(e, 2) = t0.z + te.z;
      });
}

// Sum of a per-bond scalar (the bond energies).
template <class ExecSpace>
double sum_bond_scalar(const typename SystemState<ExecSpace>::Scalar& values, const char* label) {
  double e = 0;
  auto en = values;
  Kokkos::parallel_reduce(
      label, Kokkos::RangePolicy<ExecSpace>(0, static_cast<int>(en.extent(0))),
      KOKKOS_LAMBDA(const int b, double& acc) { acc += en(b); }, e);
  return e;
}

}  // namespace cntdem
