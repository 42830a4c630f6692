#pragma once
// The vdw effect: the neighbour list, rebuilt when an element has moved half
// the skin, and the scene's pair rule with its law (run/vdw_pairs.hpp).
#include "neighbor_list.hpp"
#include "run/force_stage.hpp"
#include "run/vdw_pairs.hpp"

namespace cntdem {

template <class ExecSpace>
class VdwStage final : public ForceStage<ExecSpace> {
 public:
  // The pair rule and contact law come from the scene's [vdw] table (see run/vdw_stage.hpp);
  // the rule may widen the neighbour list's reach before the list is made.
  VdwStage(const SystemState<ExecSpace>& s, const Scene& sc, const TubeParams& p, NeighborParams np)
      : pairs_(make_vdw_pairs(s, sc, p, np)), nlist_(s, np), n_(s.n) {}
  std::string label() const override { return "vdw"; }
  // The rebuild check reads the flag the last move raised or not where it is valid for this step
  // (kernels/motion_watch.hpp), else measures the positions itself: the same decision either way.
  // Either way the flag is down for the coming move (a build lowers it), which checks against the
  // list's criterion.
  void compute(const SystemState<ExecSpace>& s, const StepContext& ctx, KernelTimers& timers) override {
    bool rebuild = false;
    timers.time("vdw::displacement_check", [&] {
      const MotionWatch<ExecSpace>& watch = nlist_.motion_watch();
      const bool checked = watch.valid_for_step == ctx.step;
      rebuild = checked ? nlist_.needs_rebuild(watch.read()) : nlist_.needs_rebuild(s);
      if (!checked && !rebuild) watch.lower();
    });
    if (rebuild) {
      timers.time("vdw::neighbor_build", [&] { nlist_.build(s); });
      build_count_(0) = nlist_.builds();
      stale_(0) = 0;
      for (int c = 0; c < 3; ++c) build_box_(c) = nlist_.build_box_length()[c];
    }
    pairs_->compute(s, nlist_, timers);
  }
  std::vector<std::pair<std::string, double>> energies() const override { return {{"vdw", pairs_->energy()}}; }
  void check() const override { pairs_->check(); }
  void enable_virial() override { pairs_->enable_virial(n_); }
  bool virial(const SystemState<ExecSpace>& s, Tensor3& w) const override {
    w += pairs_->virial(s, nlist_);
    return true;
  }
  void record(nlohmann::json& rec) const override {
    rec["neighbor_list"] = {
        {"builds", nlist_.builds()}, {"pairs", nlist_.pairs()}, {"memory_bytes", nlist_.memory_bytes()}};
  }
  // The candidate set and the rebuild schedule depend on where the list was
  // last built, so a restart rebuilds it at those positions (then puts the
  // current ones back): the continuation sees exactly the same list.
  void checkpoint_views(StateRegistry<ExecSpace>& r) const override {
    r.add("vdw.neighbor_list.build_positions", nlist_.build_positions(), {ValueRule::finite()});
    r.add("vdw.neighbor_list.builds", build_count_, {ValueRule::integers_from(0, "a build count")});
    r.add("vdw.neighbor_list.build_box_length", build_box_, {ValueRule::finite()});
    r.add("vdw.neighbor_list.stale", stale_,
          {ValueRule::integers_in(0, 1, "0 or 1 (a topology change awaits a rebuild)")});
  }
  // Broken bonds changed the exclusions and runs: rebuild at the next step.
  void after_topology_change(const SystemState<ExecSpace>&) override {
    nlist_.invalidate();
    stale_(0) = 1;
  }
  void after_restore(const SystemState<ExecSpace>& s) override {
    nlist_.motion_watch().valid_for_step = -1;
    nlist_.motion_watch().lower();
    nlist_.set_build_count(0);  // never built yet: the next step builds it
    if (build_count_(0) == 0) return;
    typename SystemState<ExecSpace>::Vec now("cntdem::vdw::restore_positions", s.n);
    Kokkos::deep_copy(now, s.x);
    Kokkos::deep_copy(s.x, nlist_.build_positions());
    SystemState<ExecSpace> at_build = s;  // and in the box as it was then (deform_box)
    for (int c = 0; c < 3; ++c)
      if (s.box.periodic[c]) at_build.box.length[c] = build_box_(c);
    nlist_.build(at_build);
    Kokkos::deep_copy(s.x, now);
    nlist_.set_build_count(build_count_(0));
    if (stale_(0)) nlist_.invalidate();
  }
  MotionWatch<ExecSpace>* motion_watch() override { return &nlist_.motion_watch(); }
  const MotionWatch<ExecSpace>& motion() const { return nlist_.motion_watch(); }
  const NeighborList<ExecSpace>& neighbors() const { return nlist_; }
  Kokkos::View<int*, DeviceOf<ExecSpace>> contact_count() const { return pairs_->contact_count(); }

 private:
  std::unique_ptr<VdwPairs<ExecSpace>> pairs_;  // built first: it sets the list's reach
  NeighborList<ExecSpace> nlist_;
  Kokkos::View<long*, Kokkos::HostSpace> build_count_{"cntdem::vdw::build_count",
                                                      1};                  // mirrors nlist_.builds(), for checkpoints
  Kokkos::View<long*, Kokkos::HostSpace> stale_{"cntdem::vdw::stale", 1};  // an invalidation awaits the rebuild
  Kokkos::View<double*, Kokkos::HostSpace> build_box_{"cntdem::vdw::build_box_length", 3};  // the box at the last build
  int n_ = 0;
};

}  // namespace cntdem
