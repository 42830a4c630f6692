#pragma once
// Applies the incremental parallel-bond law to every bond, then gathers the
// bond forces and moments onto the elements through the element->bond
// incidence list (kernels/bond_gather.hpp: per element, fixed order, no
// atomics).
#include "bond_gather.hpp"
#include "parallel_bond.hpp"
#include "system_state.hpp"

namespace cntdem {

template <class ExecSpace>
class BondForces {
 public:
  using S = SystemState<ExecSpace>;
  // mixed: the spring law in float (kernels/force_precision.hpp), chosen here once;
  // bending: linear, or rippling past a critical curvature (kernels/bending_law.hpp).
  explicit BondForces(const S& s, bool mixed = false, const BendingLaw& bending = BendingLaw{})
      : mixed_(mixed),
        bending_(bending),
        critical_angle_("cntdem::bond::critical_angle", bending.linear() ? 0 : s.n_bonds),
        normal_("cntdem::bond::normal", s.n_bonds),
        shear_("cntdem::bond::shear_force", s.n_bonds),
        bend_("cntdem::bond::bend_moment", s.n_bonds),
        normal_force_("cntdem::bond::normal_force", s.n_bonds),
        twist_("cntdem::bond::twist_moment", s.n_bonds),
        force_j_("cntdem::bond::force_j", s.n_bonds),
        moment_j_("cntdem::bond::moment_j", s.n_bonds),
        contact_("cntdem::bond::contact_point", s.n_bonds),
        stiffness_(s.bond_stiffness) {
    form_bonds(s);
  }

  // Bonds are formed stress-free at the current configuration. (A member
  // function, not the constructor: nvcc allows no device lambda in a constructor.)
  void form_bonds(const S& s) {
    auto x = s.x;
    auto ends = s.bond_ends;
    auto normal = normal_;
    auto critical = critical_angle_;
    const bool rippling = !bending_.linear();
    const BendingLaw bending = bending_;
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
          if (rippling) critical(b) = bending.critical_angle(l);  // from the rest length
        });
  }

  // Advance the bond memory by the motion of the last step (dt = 0 on the
  // very first evaluation, when no motion has happened yet). remap: the last
  // move's affine box remap per axis (StepContext::remap), a relative motion
  // the velocities do not carry: it enters as the velocity remap d / dt of end
  // j relative to end i.
  void compute(const S& s, double dt, const double (&remap)[3] = {0, 0, 0}) {
    const Vec3<double> affine = dt > 0 ? Vec3<double>{remap[0] / dt, remap[1] / dt, remap[2] / dt} : Vec3<double>{};
    if (mixed_)
      compute_in<float>(s, dt, affine, "cntdem::bond::parallel_bond_incremental_float");
    else
      compute_in<double>(s, dt, affine, "cntdem::bond::parallel_bond_incremental");
  }

  // The kernel with the spring law in scalar T (public: nvcc needs that for a lambda).
  template <class T>
  void compute_in(const S& s, double dt, const Vec3<double> affine, const char* label) {
    const bool remapped = affine.x != 0 || affine.y != 0 || affine.z != 0;
    auto x = s.x, v = s.v, w = s.omega;
    auto ends = s.bond_ends;
    auto stiff = s.bond_stiffness;
    auto normal = normal_, shear = shear_, bend = bend_;
    auto fn = normal_force_, tw = twist_;
    auto fj = force_j_, mj = moment_j_, xc = contact_;
    auto intact = s.bond_intact;
    auto critical = critical_angle_;
    const bool rippling = !bending_.linear();
    const double ratio = bending_.ratio;
    const BoxImage box(s.box);
    Kokkos::parallel_for(
        label, Kokkos::RangePolicy<ExecSpace>(0, s.n_bonds), KOKKOS_LAMBDA(const int b) {
          const int i = ends(b, 0), j = ends(b, 1);
          if (!intact(b)) {  // broken: no load, no memory (so no energy)
            fn(b) = tw(b) = 0;
            for (int c = 0; c < 3; ++c) shear(b, c) = bend(b, c) = fj(b, c) = mj(b, c) = 0;
            return;
          }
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
          if (remapped) {  // the box's affine motion of j relative to i (branch: other runs keep their bits)
            k.vj.x += affine.x * (k.xj.x - k.xi.x);
            k.vj.y += affine.y * (k.xj.y - k.xi.y);
            k.vj.z += affine.z * (k.xj.z - k.xi.z);
          }
          k.wi = {w(i, 0), w(i, 1), w(i, 2)};
          k.wj = {w(j, 0), w(j, 1), w(j, 2)};
          const BondStiffness st{stiff(b, 0), stiff(b, 1), stiff(b, 2), stiff(b, 3)};
          m = ParallelBondIncremental::update<T>(m, k, st, dt);
          normal(b, 0) = m.normal.x;
          normal(b, 1) = m.normal.y;
          normal(b, 2) = m.normal.z;
          fn(b) = m.normal_force;
          shear(b, 0) = m.shear_force.x;
          shear(b, 1) = m.shear_force.y;
          shear(b, 2) = m.shear_force.z;
          tw(b) = m.twist_moment;
          bend(b, 0) = m.bend_moment.x;
          bend(b, 1) = m.bend_moment.y;
          bend(b, 2) = m.bend_moment.z;
          const Vec3<double> f = ParallelBondIncremental::force_on_j(m);
          const Vec3<double> mom = ParallelBondIncremental::moment_on_j(m, st, rippling ? critical(b) : -1.0, ratio);
          fj(b, 0) = f.x;
          fj(b, 1) = f.y;
          fj(b, 2) = f.z;
          xc(b, 0) = 0.5 * (k.xi.x + k.xj.x);
          xc(b, 1) = 0.5 * (k.xi.y + k.xj.y);
          xc(b, 2) = 0.5 * (k.xi.z + k.xj.z);
          mj(b, 0) = mom.x;
          mj(b, 1) = mom.y;
          mj(b, 2) = mom.z;
        });
  }

  // force/torque += bond contributions (kernels/bond_gather.hpp).
  void gather(const S& s, const bool assign = false) const {
    gather_bond_loads(s, force_j_, moment_j_, contact_, assign);
  }

  // Elastic energy of all bonds, from the bond memory the last compute() left (the same
  // values, so the same bits as evaluating it there; only thermo steps need it, and it costs
  // four divisions per bond). In double in either precision: it is an observable of the
  // double memory, not part of the force law.
  double energy() const {
    double e = 0;
    auto shear = shear_, bend = bend_;
    auto fn = normal_force_, tw = twist_;
    auto stiff = stiffness_;
    auto critical = critical_angle_;
    const bool rippling = !bending_.linear();
    const double ratio = bending_.ratio;
    Kokkos::parallel_reduce(
        "cntdem::bond::energy", Kokkos::RangePolicy<ExecSpace>(0, static_cast<int>(fn.extent(0))),
        KOKKOS_LAMBDA(const int b, double& acc) {
          BondMemory m;  // the energy does not depend on the normal
          m.normal_force = fn(b);
          m.shear_force = {shear(b, 0), shear(b, 1), shear(b, 2)};
          m.twist_moment = tw(b);
          m.bend_moment = {bend(b, 0), bend(b, 1), bend(b, 2)};
          const BondStiffness st{stiff(b, 0), stiff(b, 1), stiff(b, 2), stiff(b, 3)};
          acc += rippling ? ParallelBondIncremental::energy(m, st, critical(b), ratio)
                          : ParallelBondIncremental::energy(m, st);
        },
        e);
    return e;
  }

  // Per-bond loads of the last compute(): force on end j at the contact point,
  // moment on end j about it.
  const typename S::Vec& force_on_j() const { return force_j_; }
  const typename S::Vec& moment_on_j() const { return moment_j_; }

  // The bond memory between steps, by name (what a checkpoint must keep):
  // calls visit(name, view) for each View.
  template <class Visit>
  void for_each_state_view(Visit&& visit) const {
    visit("normal", normal_);
    visit("normal_force", normal_force_);
    visit("shear_force", shear_);
    visit("twist_moment", twist_);
    visit("bend_moment", bend_);
  }

  bool mixed() const { return mixed_; }
  const BendingLaw& bending() const { return bending_; }

 private:
  bool mixed_;
  BendingLaw bending_;
  typename S::Scalar critical_angle_;  // per bond, rad (rippling only; empty otherwise)
  typename S::Vec normal_, shear_, bend_;
  typename S::Scalar normal_force_, twist_;
  typename S::Vec force_j_, moment_j_, contact_;
  Kokkos::View<double* [4], typename S::mem_space> stiffness_;  // the state's, per bond
};

}  // namespace cntdem
