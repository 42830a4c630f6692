#pragma once
// Bond fracture: every intact bond is tested against its strengths with the
// loads of the step (bond_strength.hpp); one that fails is marked broken for
// good in s.bond_intact, with the step, the mode, its stresses and the elastic
// energy it held. The bond kernels then give it no load. Each bond is tested
// by itself, so the result does not depend on the thread count or backend.
#include "bond_strength.hpp"
#include "periodic_box.hpp"
#include "system_state.hpp"

namespace cntdem {

template <class ExecSpace>
struct BondFractureViews {
  using mem = DeviceOf<ExecSpace>;
  // per bond: disk area A, bend inertia I, polar inertia J, radius rb, tensile and shear strength
  Kokkos::View<double* [6], mem> strength;
  Kokkos::View<long*, mem> break_step;      // -1 while intact
  Kokkos::View<int*, mem> mode;             // BondBreakMode
  Kokkos::View<double* [2], mem> stresses;  // sigma, tau when it broke (eV/A^3)
  Kokkos::View<double*, mem> released;      // elastic energy it held when it broke (eV)
};

// Returns the number of bonds that broke at `step`. `bond_energy`: the
// formulation's per-bond energy, or an empty View (then from the loads).
template <class ExecSpace>
int break_overloaded_bonds(const SystemState<ExecSpace>& s, const typename SystemState<ExecSpace>::Vec& force_j,
                           const typename SystemState<ExecSpace>::Vec& moment_j,
                           const typename SystemState<ExecSpace>::Scalar& bond_energy,
                           const BondFractureViews<ExecSpace>& f, const long step) {
  auto x = s.x;
  auto ends = s.bond_ends;
  auto stiff = s.bond_stiffness;
  auto intact = s.bond_intact;
  auto fj = force_j, mj = moment_j;
  auto en = bond_energy;
  const bool per_bond_energy = bond_energy.extent(0) > 0;
  const BoxImage box(s.box);
  const BondFractureViews<ExecSpace> v = f;
  int broke = 0;
  Kokkos::parallel_reduce(
      "cntdem::fracture::check", Kokkos::RangePolicy<ExecSpace>(0, s.n_bonds),
      KOKKOS_LAMBDA(const int b, int& count) {
        if (!intact(b)) return;
        const int i = ends(b, 0), j = ends(b, 1);
        const Vec3<double> xi{x(i, 0), x(i, 1), x(i, 2)};
        const Vec3<double> d = box.minimum_image(Vec3<double>{x(j, 0), x(j, 1), x(j, 2)} - xi);
        const Vec3<double> n = d * (1.0 / norm(d));
        const Vec3<double> F{fj(b, 0), fj(b, 1), fj(b, 2)}, M{mj(b, 0), mj(b, 1), mj(b, 2)};
        const BondStrengthLaw law{v.strength(b, 0), v.strength(b, 1), v.strength(b, 2), v.strength(b, 3)};
        const BondStresses st = law.stresses(F, M, n);
        const int m = BondStrengthLaw::mode(st, v.strength(b, 4), v.strength(b, 5));
        if (m == kBondIntact) return;
        intact(b) = 0;
        v.break_step(b) = step;
        v.mode(b) = m;
        v.stresses(b, 0) = st.sigma;
        v.stresses(b, 1) = st.tau;
        v.released(b) = per_bond_energy
                            ? en(b)
                            : BondStrengthLaw::energy(F, M, n, stiff(b, 0), stiff(b, 1), stiff(b, 2), stiff(b, 3));
        ++count;
      },
      broke);
  return broke;
}

}  // namespace cntdem
