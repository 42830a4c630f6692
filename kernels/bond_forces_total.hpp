#pragma once
// Applies the total (objective) parallel-bond law to every bond and gathers
// the loads onto the elements (kernels/bond_gather.hpp: per element, fixed
// order, no atomics). Bonds are formed stress-free in the state the class is
// built from; the reference (rest length, each end's bond frame in its body)
// never changes afterwards, so nothing is integrated and the result depends
// only on the current positions and orientations.
#include "bond_gather.hpp"
#include "parallel_bond_total.hpp"
#include "system_state.hpp"

namespace cntdem {

template <class ExecSpace>
class BondForcesTotal {
 public:
  using S = SystemState<ExecSpace>;
  // mixed: the bond law in float (kernels/force_precision.hpp), chosen here once;
  // bending: linear, or rippling past a critical curvature (kernels/bending_law.hpp).
  explicit BondForcesTotal(const S& s, bool mixed = false, const BendingLaw& bending = BendingLaw{})
      : mixed_(mixed),
        bending_(bending),
        length_("cntdem::bond::reference_length", s.n_bonds),
        frame_i_("cntdem::bond::reference_frame_i", s.n_bonds),
        frame_j_("cntdem::bond::reference_frame_j", s.n_bonds),
        force_j_("cntdem::bond::force_j", s.n_bonds),
        moment_j_("cntdem::bond::moment_j", s.n_bonds),
        contact_("cntdem::bond::contact_point", s.n_bonds),
        energy_("cntdem::bond::energy", s.n_bonds) {
    form_bonds(s);
  }

  // The reference state. (Not in the constructor: nvcc forbids an extended
  // lambda in a function whose address cannot be taken.)
  void form_bonds(const S& s) {
    auto x = s.x;
    auto q = s.q;
    auto ends = s.bond_ends;
    auto len = length_;
    auto fi = frame_i_, fj = frame_j_;
    const PeriodicBox box = s.box;
    Kokkos::parallel_for(
        "cntdem::bond::form_total", Kokkos::RangePolicy<ExecSpace>(0, s.n_bonds), KOKKOS_LAMBDA(const int b) {
          const int i = ends(b, 0), j = ends(b, 1);
          const Vec3<double> xi{x(i, 0), x(i, 1), x(i, 2)};
          const Vec3<double> xj = xi + box.minimum_image(Vec3<double>{x(j, 0), x(j, 1), x(j, 2)} - xi);
          const BondReference ref = ParallelBondTotal::form(xi, xj, Quat<double>{q(i, 0), q(i, 1), q(i, 2), q(i, 3)},
                                                            Quat<double>{q(j, 0), q(j, 1), q(j, 2), q(j, 3)});
          len(b) = ref.length;
          fi(b, 0) = ref.frame_i.w;
          fi(b, 1) = ref.frame_i.x;
          fi(b, 2) = ref.frame_i.y;
          fi(b, 3) = ref.frame_i.z;
          fj(b, 0) = ref.frame_j.w;
          fj(b, 1) = ref.frame_j.x;
          fj(b, 2) = ref.frame_j.y;
          fj(b, 3) = ref.frame_j.z;
        });
  }

  // Loads and energies at the current state.
  void compute(const S& s) {
    if (mixed_)
      compute_in<float>(s, "cntdem::bond::parallel_bond_total_float");
    else
      compute_in<double>(s, "cntdem::bond::parallel_bond_total");
  }

  // The kernel with the bond law in scalar T (public: nvcc needs that for a lambda).
  template <class T>
  void compute_in(const S& s, const char* label) {
    auto x = s.x;
    auto q = s.q;
    auto ends = s.bond_ends;
    auto stiff = s.bond_stiffness;
    auto len = length_;
    auto rfi = frame_i_, rfj = frame_j_;
    auto fj = force_j_, mj = moment_j_, xc = contact_;
    auto energy = energy_;
    auto intact = s.bond_intact;
    const PeriodicBox box = s.box;
    const BendingLaw bending = bending_;
    Kokkos::parallel_for(
        label, Kokkos::RangePolicy<ExecSpace>(0, s.n_bonds), KOKKOS_LAMBDA(const int b) {
          const int i = ends(b, 0), j = ends(b, 1);
          if (!intact(b)) {  // broken: no load, no energy
            for (int c = 0; c < 3; ++c) fj(b, c) = mj(b, c) = 0, xc(b, c) = x(i, c);
            energy(b) = 0;
            return;
          }
          const Vec3<double> xi{x(i, 0), x(i, 1), x(i, 2)};
          // end j as seen from end i: the bond may cross a periodic boundary
          const Vec3<double> xj = xi + box.minimum_image(Vec3<double>{x(j, 0), x(j, 1), x(j, 2)} - xi);
          BondReference ref;
          ref.length = len(b);
          ref.frame_i = {rfi(b, 0), rfi(b, 1), rfi(b, 2), rfi(b, 3)};
          ref.frame_j = {rfj(b, 0), rfj(b, 1), rfj(b, 2), rfj(b, 3)};
          const BondStiffness st{stiff(b, 0), stiff(b, 1), stiff(b, 2), stiff(b, 3)};
          const BondResponse r =
              ParallelBondTotal::evaluate<T>(xi, xj, Quat<double>{q(i, 0), q(i, 1), q(i, 2), q(i, 3)},
                                             Quat<double>{q(j, 0), q(j, 1), q(j, 2), q(j, 3)}, ref, st, bending);
          // stored as force at the midpoint and moment about it, so the
          // gather's lever arms return exactly torque_j at j; at i they give
          // -torque_j - d x force_j, which equals torque_i (rotation invariance
          // of E) and balances angular momentum by construction
          const Vec3<double> half = (xj - xi) * 0.5;
          const Vec3<double> m = r.torque_j + cross(half, r.force_j);
          fj(b, 0) = r.force_j.x;
          fj(b, 1) = r.force_j.y;
          fj(b, 2) = r.force_j.z;
          mj(b, 0) = m.x;
          mj(b, 1) = m.y;
          mj(b, 2) = m.z;
          xc(b, 0) = xi.x + half.x;
          xc(b, 1) = xi.y + half.y;
          xc(b, 2) = xi.z + half.z;
          energy(b) = r.energy;
        });
  }

  void gather(const S& s, const bool assign = false) const {
    gather_bond_loads(s, force_j_, moment_j_, contact_, assign);
  }
  double energy() const { return sum_bond_scalar<ExecSpace>(energy_, "cntdem::bond::energy"); }

  // Per-bond loads of the last compute(): force on end j at the contact point,
  // moment on end j about it.
  const typename S::Vec& force_on_j() const { return force_j_; }
  const typename S::Vec& moment_on_j() const { return moment_j_; }
  const typename S::Scalar& energy_of_bond() const { return energy_; }

  // The reference state, by name (what a checkpoint must keep): calls
  // visit(name, view) for each View.
  template <class Visit>
  void for_each_state_view(Visit&& visit) const {
    visit("reference_length", length_);
    visit("reference_frame_i", frame_i_);
    visit("reference_frame_j", frame_j_);
  }

  bool mixed() const { return mixed_; }
  const BendingLaw& bending() const { return bending_; }

 private:
  bool mixed_;
  BendingLaw bending_;
  typename S::Scalar length_;
  typename S::Quat frame_i_, frame_j_;  // (w,x,y,z): bond frame in each end's body frame
  typename S::Vec force_j_, moment_j_, contact_;
  typename S::Scalar energy_;
};

}  // namespace cntdem
