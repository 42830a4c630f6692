#pragma once
// vdW forces with the paper's `nearest` pair rule: each element i interacts
// only with its nearest element in each adjacent tube segment, where a segment
// is a contiguous run of in-cutoff candidates that follow each other along one
// fragment of chain (bonded neighbours, from the chain topology: the list's
// NeighborPairInfo run bit), so a broken bond ends a segment. Each directed choice
// i -> j carries weight 1/2, so for aligned parallel tubes every element gets
// exactly one pair energy, and Newton's third law holds pair by pair.
//
// Two passes, no atomics: (1) each element sums the forces its choices put on
// it (force h (x_j - x_i), h = -g/2 of the law) and marks the choice i -> j in
// j's own row, at the reverse entry of the pair (NeighborPairInfo); (2) each
// element adds its own sum and, in one pass over its row, the reactions of the
// marked neighbours -- d and h recomputed from the positions by the same
// operations as at the choice, so the same bits -- and clears the marks (on a
// GPU the chooser stores h beside its mark, so the gather reads it instead of
// evaluating the law again; the same bits either way). Sums
// run in a fixed order (choice order, then row order), so results are identical
// for every thread count; a GPU's lanes split a row's sum (kernels/row_policy.hpp),
// which changes its rounding only.
//
// Law: the contact law evaluator (VdwEq1, VdwEq2Tabulated, VdwTapered<...>), anything with
// cutoff2 and pair(r2, V, g); the loop is the same for all of them.
#include "neighbor_list.hpp"
#include "vdw_law.hpp"
#include "vdw_nearest_choose.hpp"
#include "vdw_nearest_gather.hpp"
#include "virial.hpp"

#include <stdexcept>

namespace cntdem {

// LaneStash: whether a row's lanes stash each entry's reads and law for the walking lane (the
// default on a GPU) or fill a chunk of distances only (the host's walk); the same choices and bits
// either way (vdw_nearest_choose.hpp), so the tests run the stash on the host too.
template <class ExecSpace, class Law = VdwEq1, bool LaneStash = !RowPolicy<ExecSpace>::on_host>
class VdwNearest {
 public:
  using S = SystemState<ExecSpace>;
  using mem = typename S::mem_space;
  using policy = Kokkos::RangePolicy<ExecSpace>;
  using Rows = RowPolicy<ExecSpace>;
  using Choose = NearestChoose<ExecSpace, Law, LaneStash>;
  using Gather = NearestGather<ExecSpace, Law>;
  static constexpr bool kStoreFactor = Choose::kStoreFactor;
  // The lanes per row a GPU gives both passes: about 1.6e5 threads' worth, at least one (a lane
  // then walks its row directly, in a range kernel). On an H200 that is 32 lanes up to 5000 rows,
  // 4 at 3e4 and 1 from 1e5 on: the best of the sweep (or within 1%) at each size measured, but
  // 1e4 rows, which get 16 (32 ran 6% faster than 8 there). The one-lane kernel ran the film 1.6x
  // faster than 32 lanes at 1e5 rows and 1.5x faster than 4 at 1e6
  // (perf/results/gpu/h200_9942bcc_vs_f16b285/row_lanes_9942bcc.md).
  static constexpr double kFillThreads = 1.6e5;
  static constexpr int kMinLanes = 1;

  VdwNearest(const S& s, const Law& law)
      : law_(law),
        n_choice_("cntdem::vdw::n_choice", s.n),
        own_force_("cntdem::vdw::own_force", s.n),
        energy_("cntdem::vdw::energy", s.n) {}

  // The neighbour list must carry NeighborPairInfo (run continuation, reverse entries).
  static void require(NeighborParams& p) { p.pair_info = true; }

  // Pass 1: choose pairs, evaluate the law, mark each choice in the chosen element's row.
  void choose(const S& s, const NeighborList<ExecSpace>& nl) {
    if (!nl.has_pair_info()) throw std::logic_error("vdW nearest rule: the neighbour list carries no pair info");
    // One mark per list entry, all zero between steps (the gather clears what the choice set);
    // a new allocation of the list's rows gets new, zeroed marks.
    // A factor is read only where its mark is set, so it needs no initial value.
    if (mark_.extent(0) != nl.neighbors().extent(0)) {
      mark_ = Kokkos::View<unsigned char*, mem>("cntdem::vdw::chosen_by", nl.neighbors().extent(0));
      if constexpr (kStoreFactor) {
        factor_ = Kokkos::View<double*, mem>();  // free the old one first
        factor_ = Kokkos::View<double*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "cntdem::vdw::chosen_h"),
                                             nl.neighbors().extent(0));
      }
    }
    Choose c = bind<Choose>(s, nl);
    c.info = nl.pair_info();
    c.n_choice = n_choice_;
    c.energy = energy_;
    c.vir = virial_;
    c.want_virial = virial_.extent(0) > 0;
    const Rows rows = Rows::for_rows(s.n, kMinLanes, kFillThreads);
    c.stash_chunk = rows.lanes * Choose::kStashPerLane;
    c.run(rows);
  }

  // From now on pass 1 also keeps each element's virial (the stress).
  void enable_virial(const int n) { virial_ = Kokkos::View<double* [9], mem>("cntdem::vdw::virial", n); }
  // The virial of the last pass 1 (enable_virial() first).
  Tensor3 virial() const { return sum_virial_rows<ExecSpace>(virial_, "cntdem::vdw::virial_sum"); }

  // Pass 2: force(i) += own choices + reactions from the neighbours that chose i (in row
  // order), clearing their marks for the next step (vdw_nearest_gather.hpp).
  void gather(const S& s, const NeighborList<ExecSpace>& nl) const {
    Gather g = bind<Gather>(s, nl);
    g.f = s.force;
    g.run(Rows::for_rows(s.n, kMinLanes, kFillThreads));
  }

  double energy() const {
    double e = 0;
    auto en = energy_;
    Kokkos::parallel_reduce(
        "cntdem::vdw::energy", policy(0, static_cast<int>(en.extent(0))),
        KOKKOS_LAMBDA(const int i, double& acc) { acc += en(i); }, e);
    return e;
  }
  const Kokkos::View<int*, mem>& choice_count() const { return n_choice_; }
  const Kokkos::View<int*, mem>& contact_count() const { return n_choice_; }

 private:
  // A pass's functor with what both passes read: positions, list, own sums, marks, factors, law, box.
  template <class Pass>
  Pass bind(const S& s, const NeighborList<ExecSpace>& nl) const {
    Pass p;
    p.x = s.x;
    p.offsets = nl.offsets();
    p.nb = nl.neighbors();
    p.own = own_force_;
    p.mark = mark_;
    p.factor = factor_;
    p.law = law_;
    p.box = BoxImage(s.box);
    p.image_free = nl.image_free_region(s);
    p.n = s.n;
    return p;
  }

  Law law_;
  Kokkos::View<int*, mem> n_choice_;
  Kokkos::View<double* [3], mem> own_force_;  // per element: the sum of its choices' forces, in choice order
  Kokkos::View<double*, mem> energy_;
  Kokkos::View<double* [9], mem> virial_;   // per element, when the stress is wanted
  Kokkos::View<unsigned char*, mem> mark_;  // per list entry: 1 where the neighbour chose this element
  Kokkos::View<double*, mem> factor_;       // per list entry, where marked, on a GPU: the chooser's h
};

}  // namespace cntdem
