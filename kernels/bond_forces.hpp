#pragma once
// Applies the parallel-bond law to every bond, then gathers the bond forces and
// moments onto the elements through the element->bond incidence list. The
// gather is per element, so sums are in a fixed order on every backend
// (bitwise-reproducible, no atomics).
#include "parallel_bond.hpp"
#include "system_state.hpp"

namespace cntdem {

template <class ExecSpace>
class BondForces {
 public:
  using S = SystemState<ExecSpace>;
  explicit BondForces(const S& s)
      : normal_("cntdem::bond::normal", s.n_bonds),
        shear_("cntdem::bond::shear_force", s.n_bonds),
        bend_("cntdem::bond::bend_moment", s.n_bonds),
        normal_force_("cntdem::bond::normal_force", s.n_bonds),
        twist_("cntdem::bond::twist_moment", s.n_bonds),
        force_j_("cntdem::bond::force_j", s.n_bonds),
        moment_j_("cntdem::bond::moment_j", s.n_bonds),
        contact_("cntdem::bond::contact_point", s.n_bonds),
        energy_("cntdem::bond::energy", s.n_bonds) {
    form_bonds(s);
  }

  // Bonds are formed stress-free at the current configuration. (A member
  // function, not the constructor: nvcc allows no device lambda in a constructor.)
  void form_bonds(const S& s) {
    auto x = s.x;
    auto ends = s.bond_ends;
    auto normal = normal_;
    const PeriodicBox box = s.box;
    Kokkos::parallel_for(
        "cntdem::bond::init", Kokkos::RangePolicy<ExecSpace>(0, s.n_bonds), KOKKOS_LAMBDA(const int b) {
          const int i = ends(b, 0), j = ends(b, 1);
          double dx = x(j, 0) - x(i, 0), dy = x(j, 1) - x(i, 1), dz = x(j, 2) - x(i, 2);
          box.minimum_image(dx, dy, dz);
          const double l = math::sqrt(dx * dx + dy * dy + dz * dz);
          normal(b, 0) = dx / l;
          normal(b, 1) = dy / l;
          normal(b, 2) = dz / l;
        });
  }

  // Advance the bond memory by the motion of the last step (dt = 0 on the
  // very first evaluation, when no motion has happened yet).
  void compute(const S& s, double dt) {
    auto x = s.x, v = s.v, w = s.omega;
    auto ends = s.bond_ends;
    auto stiff = s.bond_stiffness;
    auto normal = normal_, shear = shear_, bend = bend_;
    auto fn = normal_force_, tw = twist_;
    auto fj = force_j_, mj = moment_j_, xc = contact_;
    auto energy = energy_;
    const PeriodicBox box = s.box;
    Kokkos::parallel_for(
        "cntdem::bond::parallel_bond_incremental", Kokkos::RangePolicy<ExecSpace>(0, s.n_bonds),
        KOKKOS_LAMBDA(const int b) {
          const int i = ends(b, 0), j = ends(b, 1);
          BondMemory m;
          m.normal = {normal(b, 0), normal(b, 1), normal(b, 2)};
          m.normal_force = fn(b);
          m.shear_force = {shear(b, 0), shear(b, 1), shear(b, 2)};
          m.twist_moment = tw(b);
          m.bend_moment = {bend(b, 0), bend(b, 1), bend(b, 2)};
          BondKinematics k;
          k.xi = {x(i, 0), x(i, 1), x(i, 2)};
          // end j as seen from end i: the bond may cross a periodic boundary
          k.xj = k.xi + box.minimum_image(Vec3<double>{x(j, 0), x(j, 1), x(j, 2)} - k.xi);
          k.vi = {v(i, 0), v(i, 1), v(i, 2)};
          k.vj = {v(j, 0), v(j, 1), v(j, 2)};
          k.wi = {w(i, 0), w(i, 1), w(i, 2)};
          k.wj = {w(j, 0), w(j, 1), w(j, 2)};
          const BondStiffness st{stiff(b, 0), stiff(b, 1), stiff(b, 2), stiff(b, 3)};
          m = ParallelBondIncremental::update(m, k, st, dt);
          normal(b, 0) = m.normal.x; normal(b, 1) = m.normal.y; normal(b, 2) = m.normal.z;
          fn(b) = m.normal_force;
          shear(b, 0) = m.shear_force.x; shear(b, 1) = m.shear_force.y; shear(b, 2) = m.shear_force.z;
          tw(b) = m.twist_moment;
          bend(b, 0) = m.bend_moment.x; bend(b, 1) = m.bend_moment.y; bend(b, 2) = m.bend_moment.z;
          const Vec3<double> f = ParallelBondIncremental::force_on_j(m);
          const Vec3<double> mom = ParallelBondIncremental::moment_on_j(m);
          fj(b, 0) = f.x; fj(b, 1) = f.y; fj(b, 2) = f.z;
          xc(b, 0) = 0.5 * (k.xi.x + k.xj.x);
          xc(b, 1) = 0.5 * (k.xi.y + k.xj.y);
          xc(b, 2) = 0.5 * (k.xi.z + k.xj.z);
          mj(b, 0) = mom.x; mj(b, 1) = mom.y; mj(b, 2) = mom.z;
          energy(b) = ParallelBondIncremental::energy(m, st);
        });
  }

  // force/torque += bond contributions. The force acts at the contact point,
  // so each end also receives the moment of that force about its centre.
  void gather(const S& s) const {
    auto x = s.x, f = s.force, t = s.torque;
    auto offsets = s.incidence_offsets, inc = s.incidence;
    auto fj = force_j_, mj = moment_j_, xc = contact_;
    const PeriodicBox box = s.box;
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
          f(e, 0) += fe.x; f(e, 1) += fe.y; f(e, 2) += fe.z;
          t(e, 0) += te.x; t(e, 1) += te.y; t(e, 2) += te.z;
        });
  }

  double energy() const {
    double e = 0;
    auto en = energy_;
    Kokkos::parallel_reduce(
        "cntdem::bond::energy", Kokkos::RangePolicy<ExecSpace>(0, static_cast<int>(en.extent(0))),
        KOKKOS_LAMBDA(const int b, double& acc) { acc += en(b); }, e);
    return e;
  }

 private:
  typename S::Vec normal_, shear_, bend_;
  typename S::Scalar normal_force_, twist_;
  typename S::Vec force_j_, moment_j_, contact_;
  typename S::Scalar energy_;
};

}  // namespace cntdem
