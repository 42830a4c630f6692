#pragma once
// Host-side construction of the vdW contact-law evaluators (kernels/vdw_law.hpp,
// vdw_tabulated.hpp, vdw_taper.hpp) from a tube type's parameters.
#include <cmath>
#include <vector>

#include "params/tube_params.hpp"
#include "params/vdw_eq2_table.hpp"
#include "run/spline_table.hpp"
#include "vdw_law.hpp"
#include "vdw_law_float.hpp"
#include "vdw_tabulated.hpp"
#include "vdw_taper.hpp"

namespace cntdem {

// Uniform intervals of the Eq. (2) table between the core switch and the cutoff: 128 keep the
// interpolation error of each part below ~1e-9 relative (test_vdw_tabulated measures it).
inline constexpr int kVdwEq2TableIntervals = 128;

inline VdwEq1 make_vdw_law(const TubeParams& p, double core_switch_D) {
  VdwEq1 law;
  law.four_eps = 4.0 * p.eps_prime;
  law.A = p.A;
  law.B = p.B;
  law.r = p.tube_radius;
  law.cutoff2 = p.cutoff * p.cutoff;
  law.D_switch = core_switch_D;
  law.finalize();
  return law;
}

// Eq. (2) tabulated over [core_switch_D, cutoff] and uploaded to MemSpace.
template <class MemSpace>
VdwEq2Tabulated<MemSpace> make_vdw_eq2_law(const TubeParams& p, double core_switch_D,
                                           int intervals = kVdwEq2TableIntervals) {
  const double D_cut = p.cutoff / p.tube_radius - 2.0;
  const VdwEq2Table t = tabulate_vdw_eq2(p, core_switch_D, D_cut, intervals);
  const auto coef = upload_spline_pair<MemSpace>(t.rep, t.att, "cntdem::vdw::eq2_table");
  VdwEq2Tabulated<MemSpace> law;
  law.four_eps = 4.0 * p.eps_prime;
  law.A = p.A;
  law.B = p.B;
  law.r = p.tube_radius;
  law.inv_r = 1.0 / p.tube_radius;
  law.cutoff = p.cutoff;
  law.cutoff2 = p.cutoff * p.cutoff;
  law.D_switch = core_switch_D;
  law.inv_h = 1.0 / t.rep.h;
  law.intervals = intervals;
  law.coef = coef;
  vdw_eq2_table_energy(p, t, core_switch_D, law.V_sw, law.dV_sw, law.d2V_sw);
  return law;
}

// The float evaluator of [precision] forces = "mixed" (kernels/vdw_law_float.hpp): the
// same law, its constants and table rounded to float once. width: the taper's, 0 = hard cut.
template <class MemSpace>
VdwLawFloat<MemSpace> make_vdw_law_float(const TubeParams& p, double core_switch_D, bool eq2, double width) {
  VdwLawFloat<MemSpace> f;
  f.cutoff = p.cutoff;
  f.cutoff2 = p.cutoff * p.cutoff;
  f.r = p.tube_radius;
  f.eq1 = make_vdw_law(p, core_switch_D).in<float>();
  f.use_eq2 = eq2;
  if (eq2) {
    const VdwEq2Tabulated<MemSpace> d = make_vdw_eq2_law<MemSpace>(p, core_switch_D);
    auto& o = f.eq2;
    o.four_eps = static_cast<float>(d.four_eps);
    o.A = static_cast<float>(d.A);
    o.B = static_cast<float>(d.B);
    o.r = static_cast<float>(d.r);
    o.inv_r = static_cast<float>(d.inv_r);
    o.cutoff = d.cutoff;
    o.cutoff2 = d.cutoff2;
    o.D_switch = static_cast<float>(d.D_switch);
    o.inv_h = static_cast<float>(d.inv_h);
    o.intervals = d.intervals;
    o.V_sw = static_cast<float>(d.V_sw);
    o.dV_sw = static_cast<float>(d.dV_sw);
    o.d2V_sw = static_cast<float>(d.d2V_sw);
    auto hd = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), d.coef);
    Kokkos::View<float* [8], MemSpace> coef("cntdem::vdw::eq2_table_float", d.intervals);
    auto h = Kokkos::create_mirror_view(coef);
    for (int k = 0; k < d.intervals; ++k)
      for (int c = 0; c < 8; ++c) h(k, c) = static_cast<float>(hd(k, c));
    Kokkos::deep_copy(coef, h);
    o.coef = coef;
  }
  f.tapered = width > 0;
  if (f.tapered) {
    f.L_on = p.cutoff - width;
    f.inv_width = 1.0 / width;
  }
  return f;
}

// The law with a C2 taper over the last `width` of its cutoff.
template <class Law>
VdwTapered<Law> make_tapered(const Law& law, double cutoff, double width) {
  VdwTapered<Law> t;
  t.law = law;
  t.cutoff = cutoff;
  t.cutoff2 = cutoff * cutoff;
  t.L_on = cutoff - width;
  t.inv_width = 1.0 / width;
  return t;
}

}  // namespace cntdem
