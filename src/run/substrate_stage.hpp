#pragma once
// The substrate effect: a flat graphite wall attracting every element with
// the coarse-grained vdW of a half-space (kernels/substrate.hpp; law and
// derivation: src/params/substrate_law.hpp, docs/model.md, Substrate).
#include <cmath>
#include <cstdio>
#include <string>

#include "substrate.hpp"
#include "bond_gather.hpp"
#include "params/substrate_law.hpp"
#include "params/tube_params.hpp"
#include "run/force_stage.hpp"
#include "run/spline_table.hpp"
#include "scene/scene.hpp"
#include "system/host_system.hpp"

namespace cntdem {

// The wall the scene describes (src/effects/substrate_effect.cpp).
inline SubstrateWall substrate_wall(const Scene& scene) {
  const EffectParams& p = scene.effect_params.at("substrate");
  const std::string& n = p.choice("normal");  // "+z", "-x", ...
  SubstrateWall w;
  w.sign = n[0] == '-' ? -1.0 : 1.0;
  w.axis = n[1] - 'x';
  w.height = p.number("height");
  w.velocity = p.number("velocity");
  return w;
}

// The device law for tube type p: tabulated from the core switch to the cutoff.
template <class MemSpace>
SubstrateLaw<MemSpace> make_substrate_law(const TubeParams& p, double rho_v, double cutoff_gap, double core_switch_D,
                                          SubstrateTable* table_out = nullptr) {
  const double D_cut = cutoff_gap / p.tube_radius;
  const SubstrateTable t = tabulate_substrate(p, rho_v, core_switch_D, D_cut);
  const int n = t.rep.intervals();
  const auto coef = upload_spline_pair<MemSpace>(t.rep, t.att, "cntdem::substrate::table");
  SubstrateLaw<MemSpace> law;
  law.r = p.tube_radius;
  law.P_rep = t.power.rep;
  law.P_att = t.power.att;
  law.D_lo = core_switch_D;
  law.D_cut = D_cut;
  law.inv_h = 1.0 / t.rep.h;
  law.intervals = n;
  law.coef = coef;
  substrate_table_energy(t, core_switch_D, law.V_sw, law.dV_sw);
  double dv;
  substrate_table_energy(t, D_cut, law.V_cut, dv);
  if (table_out) *table_out = t;
  return law;
}

template <class ExecSpace>
class SubstrateStage final : public ForceStage<ExecSpace> {
 public:
  using S = SystemState<ExecSpace>;
  SubstrateStage(const S& s, const Scene& scene, const HostSystem& host)
      : wall_(substrate_wall(scene)), energy_("cntdem::substrate::energy", s.n) {
    const EffectParams& p = scene.effect_params.at("substrate");
    const TubeParams& t = host.types.at(0);
    if (host.box.periodic[wall_.axis])
      throw SceneError(scene.source, "substrate.normal",
                       "the wall's normal (" + p.choice("normal") +
                           ") is along a periodic direction of the box: a wall needs an open direction");
    rho_v_ = p.number("atom_density");
    cutoff_gap_ = p.number("cutoff");
    core_D_ = p.number("core_switch_D");
    if (!(cutoff_gap_ > 2 * core_D_ * t.tube_radius))
      throw SceneError(scene.source, "substrate.cutoff",
                       "must be more than twice the core switch gap core_switch_D r = " +
                           std::to_string(core_D_ * t.tube_radius) + " A");
    // an element that starts inside the wall's repulsive core is a misplaced scene
    for (int i = 0; i < host.n; ++i) {
      const double gap = wall_.above(host.x[3 * i + wall_.axis], 0.0) - t.tube_radius;
      if (gap < core_D_ * t.tube_radius) {
        char buf[320];
        std::snprintf(buf, sizeof buf,
                      "element %d starts with its outer wall %.4g A from the substrate surface, inside the wall's "
                      "repulsive core (gaps below core_switch_D r = %.3g A): place the tubes above the wall, or the "
                      "wall below them",
                      i, gap, core_D_ * t.tube_radius);
        throw SceneError(scene.source, "substrate.height", buf);
      }
    }
    law_ = make_substrate_law<typename S::mem_space>(t, rho_v_, cutoff_gap_, core_D_, &table_);
    spacing_ = t.spacing;
  }
  std::string label() const override { return "substrate"; }
  void compute(const S& s, const StepContext& step, KernelTimers& timers) override {
    time_ = step.time;
    timers.time("substrate::forces", [&] { apply_substrate(s, law_, wall_, step.time, energy_); });
  }
  // The wall is fixed while the system is strained: only the normal-normal
  // component, F_a (x_a - height) = -dV/dH H per element.
  bool virial(const S& s, Tensor3& w) const override {
    auto x = s.x;
    const auto l = law_;
    const SubstrateWall wl = wall_;
    const double t = time_;
    double sum = 0;
    Kokkos::parallel_reduce(
        "cntdem::substrate::virial", Kokkos::RangePolicy<ExecSpace>(0, s.n),
        KOKKOS_LAMBDA(const int i, double& acc) {
          const double H = wl.above(x(i, wl.axis), t);
          double V, dVdH;
          if (l.at_height(H, V, dVdH)) acc -= dVdH * H;
        },
        sum);
    w.v[4 * wall_.axis] += sum;
    return true;
  }
  std::vector<std::pair<std::string, double>> energies() const override {
    return {{"substrate", sum_bond_scalar<ExecSpace>(energy_, "cntdem::substrate::energy_sum")}};
  }
  void record(nlohmann::json& rec) const override {
    auto e = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), energy_);
    long in_range = 0;
    double total = 0;
    for (std::size_t i = 0; i < e.extent(0); ++i)
      if (e(i) != 0) ++in_range, total += e(i);
    double gap_min = 0, v_min = 0;
    law_minimum(gap_min, v_min);
    rec["substrate"] = {{"axis", std::string(1, static_cast<char>('x' + wall_.axis))},
                        {"side", wall_.sign > 0 ? "above" : "below"},
                        {"height_A", wall_.height},
                        {"velocity_A_per_ps", wall_.velocity},
                        {"atom_density_per_A3", rho_v_},
                        {"cutoff_gap_A", cutoff_gap_},
                        {"energy_shift_eV", law_.V_cut},
                        {"law_equilibrium_gap_A", gap_min},
                        {"law_minimum_energy_per_length_eV_per_nm", v_min / spacing_ * 10},
                        {"elements_in_range", in_range},
                        {"energy_eV", total},
                        {"energy_per_length_in_range_eV_per_nm", in_range ? total / (in_range * spacing_) * 10 : 0.0}};
  }

 private:
  // The (shifted) law's minimum over the gap: a scan, then golden section.
  void law_minimum(double& gap, double& v) const {
    const double r = law_.r;
    auto V = [&](double D) {
      double e, d;
      substrate_table_energy(table_, D, e, d);
      return e - law_.V_cut;
    };
    double best = law_.D_lo;
    for (int k = 0; k <= 2000; ++k) {
      const double D = law_.D_lo + (law_.D_cut - law_.D_lo) * k / 2000.0;
      if (V(D) < V(best)) best = D;
    }
    const double step = (law_.D_cut - law_.D_lo) / 2000.0, g = 0.5 * (std::sqrt(5.0) - 1);
    double a = std::max(law_.D_lo, best - step), b = std::min(law_.D_cut, best + step);
    for (int it = 0; it < 80; ++it) {
      const double c = b - g * (b - a), d = a + g * (b - a);
      (V(c) < V(d) ? b : a) = V(c) < V(d) ? d : c;
    }
    gap = 0.5 * (a + b) * r;
    v = V(0.5 * (a + b));
  }

  SubstrateWall wall_;
  SubstrateLaw<typename S::mem_space> law_;
  SubstrateTable table_;
  typename S::Scalar energy_;
  double rho_v_ = 0, cutoff_gap_ = 0, core_D_ = 0, spacing_ = 0;
  double time_ = 0;  // of the last compute
};

}  // namespace cntdem
