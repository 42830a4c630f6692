#pragma once
// Whether an element has moved far enough from the neighbour list's build positions for the list
// to be rebuilt. The integrator's move writes every position anyway, so it can decide this as it
// goes: each element compares its own displacement with the list's criterion and, only if it is
// over, raises one flag. The rebuild check then costs no kernel and no pass over the positions of
// its own, only the read of one int (on a GPU the per-step wait for the move stays; the launch
// goes, and the flag lives in pinned host memory, so the read is no copy).
//
// A flag, not the largest displacement: a max-reduction is slow on a GPU (Kokkos launches one
// over a range with at most as many blocks as a block has threads: a 10^3-element move ran on one
// multiprocessor, 16 us of a 90 us step on an H200), while the flag costs the plain loop. Since
// 2 sqrt(d^2) + dL is monotone in d^2, "some element is over" and "the largest is over" are the
// same decision, bit for bit.
//
// The flag is kept only while nothing else has moved the elements since: `valid_for_step` is the
// step whose starting positions the move checked, and the simulation sets it to -1 whenever
// something other than a checking move writes positions (a box strain, a restore, a fault
// injected for a test). Where it is -1 the check measures the positions itself and lowers the
// flag, so a stale flag is never used; a rebuild lowers it too.
#include "kokkos_compat.hpp"
#include "periodic_box.hpp"
#include "system_state.hpp"

#include <algorithm>
#include <cmath>

namespace cntdem {

// The squared distance of element i from its reference position, through the minimum image:
// folding positions into a periodic box moves them by a box edge, which is not motion.
template <class Vec>
KOKKOS_INLINE_FUNCTION double squared_displacement(const Vec& x, const Vec& ref, const BoxImage& box, const int i) {
  double dx = x(i, 0) - ref(i, 0), dy = x(i, 1) - ref(i, 1), dz = x(i, 2) - ref(i, 2);
  box.minimum_image(dx, dy, dz);
  return dx * dx + dy * dy + dz * dz;
}

// When the list must be rebuilt (NeighborList::rebuild_criterion): an element has moved d from
// its build position with 2 d + dL > skin, dL the largest change of a periodic box edge since the
// build (two elements moving towards each other close the gap by 2 d).
struct RebuildCriterion {
  double skin = 0;  // A
  double dL = 0;    // A
  KOKKOS_INLINE_FUNCTION bool exceeded(const double d2) const { return 2.0 * math::sqrt(d2) + dL > skin; }

  // The criterion in `box` for a list of this skin built in a box of edges build_length.
  static RebuildCriterion in_box(const double skin, const double* build_length, const PeriodicBox& box) {
    RebuildCriterion c;
    c.skin = skin;
    for (int k = 0; k < 3; ++k)
      if (box.periodic[k]) c.dL = std::max(c.dL, std::fabs(box.length[k] - build_length[k]));
    return c;
  }
};

template <class ExecSpace>
struct MotionWatch {
  using Vec = typename SystemState<ExecSpace>::Vec;
  Vec reference;                       // the positions measured from (the list's build positions)
  double skin = 0;                     // the list's skin, A
  double build_length[3] = {0, 0, 0};  // the box's edges at the list's build (kept by the list's owner)
  // 1 once a checked move found an element over the criterion; in memory the host reads directly
  Kokkos::View<int, typename HostVisibleSpace<ExecSpace>::type> moved_far{"cntdem::motion_watch::moved_far"};
  long valid_for_step = -1;  // -1: the flag is not valid

  // The flag, as the last move left it (waits for that move).
  bool read() const {
    ExecSpace().fence();
    return moved_far() != 0;
  }
  void lower() const {
    ExecSpace().fence();  // no move still running may raise it afterwards
    moved_far() = 0;
  }
};

// Runs a move's per-element body over every element; given a watch, the same kernel then checks
// each element's new position against the watch's criterion. Every element counts, frozen ones
// too: they may have moved before they froze.
template <class ExecSpace, class Body>
void move_elements(const char* label, const SystemState<ExecSpace>& s, const MotionWatch<ExecSpace>* watch,
                   const Body& body) {
  const Kokkos::RangePolicy<ExecSpace> all(0, s.n);
  if (!watch) {
    Kokkos::parallel_for(label, all, body);
    return;
  }
  const auto x = s.x, ref = watch->reference;
  const auto flag = watch->moved_far;
  const RebuildCriterion c = RebuildCriterion::in_box(watch->skin, watch->build_length, s.box);
  const BoxImage box(s.box);
  Kokkos::parallel_for(
      label, all, KOKKOS_LAMBDA(const int i) {
        body(i);
        // atomic (several elements may be over at once), but only where one is: rare
        if (c.exceeded(squared_displacement(x, ref, box, i))) Kokkos::atomic_assign(&flag(), 1);
      });
}

}  // namespace cntdem
