#pragma once
// The vdW pair rules behind one host-side interface: a rule (`nearest`, `multi`) applied
// with one contact law (Eq. (1) or tabulated Eq. (2), hard or tapered cutoff), as the scene's
// [vdw] table selects. HOOMD-style: each rule is one generic pair loop (kernels/vdw_nearest.hpp,
// vdw_multi.hpp) templated on a tiny law evaluator; the choice is made once here, on the host.
#include <cmath>
#include <memory>
#include <string>

#include "neighbor_list.hpp"
#include "run/kernel_timers.hpp"
#include "run/vdw_laws.hpp"
#include "scene/scene.hpp"
#include "vdw_multi.hpp"
#include "vdw_nearest.hpp"

namespace cntdem {

// Neighbour-list parameters of a scene's vdW effect for tube type p: cutoff 2R, the scene's skin,
// same-tube exclusion by chain distance (default 2 cutoffs) in elements.
inline NeighborParams vdw_neighbor_params(const Scene& sc, const TubeParams& p) {
  NeighborParams np;
  np.cutoff = p.cutoff;
  np.skin = sc.vdw.skin;
  const double excl = sc.vdw.exclusion > 0 ? sc.vdw.exclusion : 2.0 * p.cutoff;
  np.exclusion_index = static_cast<int>(std::ceil(excl / p.spacing - 1e-9));
  return np;
}

// A pair rule with its law, behind a host-side interface.
template <class ExecSpace>
class VdwPairs {
 public:
  virtual ~VdwPairs() = default;
  virtual void compute(const SystemState<ExecSpace>& s, const NeighborList<ExecSpace>& nl, KernelTimers& timers) = 0;
  virtual double energy() const = 0;
  // Refuses a state the rule cannot represent (multi: a tangent beyond the list's reach).
  virtual void check() const {}
  // The stress (kernels/virial.hpp): keep what the virial needs from now on; the virial of the last compute.
  virtual void enable_virial(int) {}
  virtual Tensor3 virial(const SystemState<ExecSpace>& s, const NeighborList<ExecSpace>& nl) const = 0;
  // per element: pairs (nearest) or active terms (multi) it observes; > 0 = in vdW contact
  virtual Kokkos::View<int*, DeviceOf<ExecSpace>> contact_count() const = 0;
};

template <class ExecSpace, class Law>
class VdwNearestPairs final : public VdwPairs<ExecSpace> {
 public:
  VdwNearestPairs(const SystemState<ExecSpace>& s, const Law& law) : rule_(s, law) {}
  void compute(const SystemState<ExecSpace>& s, const NeighborList<ExecSpace>& nl, KernelTimers& timers) override {
    timers.time("vdw::nearest_choose", [&] { rule_.choose(s, nl); });
    timers.time("vdw::nearest_gather", [&] { rule_.gather(s, nl); });
  }
  double energy() const override { return rule_.energy(); }
  void enable_virial(int n) override { rule_.enable_virial(n); }
  Tensor3 virial(const SystemState<ExecSpace>&, const NeighborList<ExecSpace>&) const override {
    return rule_.virial();
  }
  Kokkos::View<int*, DeviceOf<ExecSpace>> contact_count() const override { return rule_.choice_count(); }

 private:
  VdwNearest<ExecSpace, Law> rule_;
};

template <class ExecSpace, class Law>
class VdwMultiPairs final : public VdwPairs<ExecSpace> {
 public:
  VdwMultiPairs(const SystemState<ExecSpace>& s, const Law& law, int exclusion_index, double list_cutoff)
      : rule_(s, law, exclusion_index, list_cutoff) {}
  void compute(const SystemState<ExecSpace>& s, const NeighborList<ExecSpace>& nl, KernelTimers& timers) override {
    timers.time("vdw::multi_pairs", [&] { rule_.compute(s, nl); });
  }
  double energy() const override { return rule_.energy(); }
  void check() const override { rule_.check_overflow(); }
  Tensor3 virial(const SystemState<ExecSpace>& s, const NeighborList<ExecSpace>& nl) const override {
    return rule_.virial(s, nl);
  }
  Kokkos::View<int*, DeviceOf<ExecSpace>> contact_count() const override { return rule_.contact_count(); }

 private:
  VdwMulti<ExecSpace, Law> rule_;
};

// The taper width a scene asks for (0 = the default, 20% of the cutoff), checked against the
// tube: the taper must start beyond the Eq. (1) equilibrium distance so it never reshapes the well.
inline double vdw_taper_width(const Scene& sc, const TubeParams& p) {
  const double w = sc.vdw.taper_width > 0 ? sc.vdw.taper_width : 0.2 * p.cutoff;
  if (!(w < p.cutoff - p.L0))
    throw SceneError(sc.source, "vdw.taper_width",
                     "must be below cutoff - L0 = " + std::to_string(p.cutoff - p.L0) +
                         " A for this tube (the taper has to start outside the vdW well), got " + std::to_string(w) +
                         " A");
  return w;
}

template <class ExecSpace, class Law>
std::unique_ptr<VdwPairs<ExecSpace>> make_vdw_rule(const SystemState<ExecSpace>& s, const Scene& sc, const Law& law,
                                                   NeighborParams& np, double spacing) {
  if (sc.vdw.rule == VdwRule::Multi) {
    np.cutoff = VdwMulti<ExecSpace, Law>::list_cutoff(np.cutoff, spacing);
    return std::make_unique<VdwMultiPairs<ExecSpace, Law>>(s, law, np.exclusion_index, np.cutoff);
  }
  VdwNearest<ExecSpace, Law>::require(np);  // run and reverse-entry info with the list
  return std::make_unique<VdwNearestPairs<ExecSpace, Law>>(s, law);
}

// Picks law x cutoff x rule from the scene. np.cutoff may grow (the multi rule's reach).
template <class ExecSpace>
std::unique_ptr<VdwPairs<ExecSpace>> make_vdw_pairs(const SystemState<ExecSpace>& s, const Scene& sc,
                                                    const TubeParams& p, NeighborParams& np) {
  using mem = DeviceOf<ExecSpace>;
  const bool tapered = sc.vdw.cutoff == VdwCutoff::Tapered;
  if (sc.precision.forces == ForcePrecision::Mixed)  // one float evaluator for every law (kernels/vdw_law_float.hpp)
    return make_vdw_rule(s, sc,
                         make_vdw_law_float<mem>(p, sc.vdw.core_switch_D, sc.vdw.energy == VdwEnergy::Eq2,
                                                 tapered ? vdw_taper_width(sc, p) : 0.0),
                         np, p.spacing);
  if (sc.vdw.energy == VdwEnergy::Eq2) {
    const auto law = make_vdw_eq2_law<mem>(p, sc.vdw.core_switch_D);
    if (tapered) return make_vdw_rule(s, sc, make_tapered(law, p.cutoff, vdw_taper_width(sc, p)), np, p.spacing);
    return make_vdw_rule(s, sc, law, np, p.spacing);
  }
  const VdwEq1 law = make_vdw_law(p, sc.vdw.core_switch_D);
  if (tapered) return make_vdw_rule(s, sc, make_tapered(law, p.cutoff, vdw_taper_width(sc, p)), np, p.spacing);
  return make_vdw_rule(s, sc, law, np, p.spacing);
}

}  // namespace cntdem
