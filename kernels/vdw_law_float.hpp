#pragma once
// The vdW contact law of [precision] forces = "mixed": Eq. (1) or the tabulated Eq. (2),
// hard or tapered cutoff, evaluated in float (kernels/force_precision.hpp). One evaluator
// for the four combinations, picked by two run-time flags that are the same for every pair
// (no divergence), so mixed precision adds one instantiation per pair rule, not four.
//
// What stays double: the pair loop's minimum-image displacement and r2 (so the neighbour
// selection and cutoff test are those of the double run), the centre distance L, the
// surface distance D = L/r - 2 (L/r is ~2 + D: forming D in float would leave it only
// ~1e-7 absolute, i.e. ~1e-6 relative near the well at D0 ~ 0.2, amplified x10 by the
// D^-9.5 law) and the taper coordinate; float: the power laws, the table, the switch.
#include "force_precision.hpp"
#include "vdw_law.hpp"
#include "vdw_tabulated.hpp"
#include "vdw_taper.hpp"

namespace cntdem {

template <class MemSpace>
struct VdwLawFloat {
  double cutoff = 0, cutoff2 = 0;  // A, A^2
  double r = 0;                    // tube radius, A
  bool use_eq2 = false;            // false: Eq. (1); true: tabulated Eq. (2)
  bool tapered = false;
  double L_on = 0, inv_width = 0;  // taper (as VdwTapered)
  VdwEq1T<float> eq1;
  VdwEq2TabulatedT<MemSpace, float> eq2;

  KOKKOS_INLINE_FUNCTION void energy_at(double L, double& V, double& dVdL) const {
    const float D = static_cast<float>(L / r - 2.0);
    float Vf, dVf;
    if (use_eq2)
      eq2.energy(D, Vf, dVf);
    else
      eq1.energy(D, Vf, dVf);
    float dVdLf = dVf / static_cast<float>(r);
    if (tapered && L > L_on)
      apply_taper(static_cast<float>((L - L_on) * inv_width), static_cast<float>(inv_width), Vf, dVdLf);
    V = Vf;
    dVdL = dVdLf;
  }

  // Pair at squared distance r2 (< cutoff2): energy and g with force on i = g (x_i - x_j).
  KOKKOS_INLINE_FUNCTION void pair(double r2, double& V, double& g) const {
    const double L = math::sqrt(r2);
    double dVdL;
    energy_at(L, V, dVdL);
    g = L > 1e-12 ? -dVdL / L : 0.0;
  }
};

}  // namespace cntdem
